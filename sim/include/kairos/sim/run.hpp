#pragma once
// One run of kairos-sim into a run directory: scenario.resolved.yaml,
// telemetry.csv, summary.json (and, by plots.hpp, the figures).
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "kairos/scenario.hpp"
#include "kairos/sim/simulation.hpp"

namespace kairos::sim {

struct RunOptions {
  std::string out_dir;
  std::string resolved_yaml;  ///< written as scenario.resolved.yaml when not empty
  /// Called about every 5 % of the run with the fraction done.
  std::function<void(double)> progress;
};

/// Runs the scenario at `scale` and writes the run directory. Returns the summary.
nlohmann::json run_to_directory(const Scenario& scenario, double scale, const RunOptions& options);

}  // namespace kairos::sim
