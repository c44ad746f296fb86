#pragma once
// Files a run writes that must never be seen half-written (summary.json,
// checkpoints, attacker.json): written to a temporary file and renamed.
#include <string>

namespace kairos {

/// Writes `text` to `path` through `path`.tmp and a rename; throws
/// std::runtime_error naming the file when it cannot be written.
void write_atomically(const std::string& path, const std::string& text);

}  // namespace kairos
