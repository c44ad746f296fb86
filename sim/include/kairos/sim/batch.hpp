#pragma once
// Many in-process runs on every core: a sweep over scales and a Monte Carlo
// over fault seeds (kairos-sim --sweep, --seeds, --jobs). Each run is
// independent and deterministic (its own Simulation, its own directory), so
// the results do not depend on how many run at once.
#include <nlohmann/json.hpp>

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "kairos/scenario.hpp"

namespace kairos::sim {

struct BatchRun {
  double scale = 1.0;
  std::optional<std::uint64_t> seed;  ///< faults.seed of this run; none: the scenario's
  std::string out_dir;
  std::string resolved_yaml;  ///< written as scenario.resolved.yaml
};

/// One job per (scale, seed), scales outer: the run directory
/// (<out>[/scale-S][/seed-N]; scale-S with `per_scale_dirs`) and the resolved
/// scenario with the run's seed. No seeds: one job per scale, each with
/// `resolved` (the scenario's resolved YAML, load_resolved_scenario).
std::vector<BatchRun> plan_batch(const std::string& scenario_path, const std::vector<Override>& overrides,
                                 const std::string& resolved, const std::string& out_dir, const std::vector<double>& scales,
                                 const std::vector<std::uint64_t>& seeds, bool per_scale_dirs);

/// Runs every job, at most `workers` at a time; summaries in job order.
/// `done(i)` is called (from a worker) when job i finished. The first
/// error is rethrown once every worker has stopped.
std::vector<nlohmann::json> run_batch(const Scenario& scenario, const std::vector<BatchRun>& jobs, int workers,
                                      const std::function<void(std::size_t)>& done = nullptr);

/// "1-100", "1,2,5-9" -> the seeds in order; throws std::invalid_argument naming a bad item.
std::vector<std::uint64_t> parse_seeds(const std::string& text);

/// The p-quantile (0..1) of `values` by linear interpolation between the
/// closest ranks (NaNs ignored); NaN for no values.
double percentile(std::vector<double> values, double p);

/// Monte Carlo statistics of the runs of one scale: runs, deadline met,
/// and min / p5 / p50 / p95 / max of the entry time (runs that entered),
/// the final ||e||, J, the refused samples and the reader-steps that held a value (drops, delays).
nlohmann::json seed_statistics(const std::vector<nlohmann::json>& runs);

/// seed_statistics of each scale of a plan_batch's runs (`seeds` runs a scale).
std::vector<nlohmann::json> seed_statistics_by_scale(const std::vector<nlohmann::json>& runs, std::size_t seeds);

/// A Markdown table of seed_statistics, one row a scale and figure.
std::string seed_table(const std::vector<nlohmann::json>& statistics);

}  // namespace kairos::sim
