#pragma once
// One distributed run of kairos-launch, start to summary: plan the processes,
// prepare security and namespaces, start and watch them, follow the fault
// schedule on the run's clock, stop everything when one fails, retry a
// secure startup that never matched, and write the run's summary.json.
#include <nlohmann/json.hpp>

#include <atomic>
#include <string>

#include "kairos/scenario.hpp"
#include "options.hpp"

namespace kairos::tools {

struct RunResult {
  int code = 0;  ///< 0 ok, 1 failed, 130 interrupted
  nlohmann::json summary;
};

/// `resolved` is the scenario's resolved YAML (written to the run directory);
/// `interrupt` is set by the launcher's SIGINT/SIGTERM handler.
RunResult launch_one(const LaunchOptions& o, const Scenario& scenario, const std::string& resolved, double scale,
                     const std::string& dir, unsigned long long run_id, const std::atomic<int>& interrupt);

}  // namespace kairos::tools
