#pragma once
// Files a run writes that must never be seen half-written (summary.json,
// checkpoints, attacker.json): written to a temporary file and renamed.
#include <chrono>
#include <string>

namespace kairos {

/// Waits while `path` exists and is empty, up to `timeout`; returns true
/// when it has content (or does not exist: the caller's error then names
/// it), false when it was still empty. A file mounted from a ConfigMap by
/// `podman kube play` was seen empty by a container that had just started
/// (the attacker of an it.containers run exited on "got nothing").
bool wait_while_empty(const std::string& path, std::chrono::milliseconds timeout);

/// `path` exists and is not empty.
bool has_content(const std::string& path);

/// Writes `text` to `path` through `path`.tmp and a rename; throws
/// std::runtime_error naming the file when it cannot be written.
void write_atomically(const std::string& path, const std::string& text);

}  // namespace kairos
