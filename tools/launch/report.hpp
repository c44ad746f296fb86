#pragma once
// The launcher's part of a run's summary.json: what the plant wrote (if it
// got that far), the attacker's report, how the run was launched, every
// process's exit status, the process faults as they happened, and the verdict
// when the run failed or was interrupted.
#include <nlohmann/json.hpp>

#include <string>

#include "options.hpp"
#include "schedule.hpp"
#include "supervisor.hpp"

namespace kairos::tools {

struct RunOutcome {
  int code = 0;
  std::string failure;  ///< empty: none
  bool interrupted = false;
  double wall_s = 0, start_unix_s = 0;
  std::string security_dir;   ///< empty: off
  nlohmann::json events = nlohmann::json::array();  ///< crashes, restarts, startup retries
};

/// Reads <dir>/summary.json (or starts from {}), adds the launcher's fields
/// (docs/outputs.md) and writes it back atomically. Returns it.
nlohmann::json finish_summary(const LaunchOptions& o, const std::string& dir, const std::vector<Child>& children,
                              const ProcessSchedule& schedule, const RunOutcome& outcome);

}  // namespace kairos::tools
