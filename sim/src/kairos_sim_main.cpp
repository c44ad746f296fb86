// kairos-sim: the paper's method in one process, no DDS.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <thread>

#include "kairos/cli.hpp"
#include "kairos/files.hpp"
#include "kairos/scenario.hpp"
#include "kairos/sim/batch.hpp"
#include "kairos/sim/plots.hpp"
#include "kairos/sim/run.hpp"
#include "kairos/summary.hpp"

namespace fs = std::filesystem;
using kairos::Override;

namespace {

struct SimOptions {
  std::string scenario_path, out_dir, sweep, seeds;
  double scale = 1.0;
  int jobs = 0;  ///< 0: every core
  std::vector<std::string> sets;
  bool no_plots = false, quiet = false, require_deadline = false;
};

void write_results(const std::string& dir, const std::string& name, const nlohmann::json& j, const std::string& table) {
  kairos::write_atomically((fs::path(dir) / (name + ".json")).string(), j.dump(2) + "\n");
  kairos::write_atomically((fs::path(dir) / (name + ".md")).string(), table);
}

int run(const SimOptions& o) {
  std::vector<Override> overrides;
  for (const auto& s : o.sets) overrides.push_back(kairos::parse_override(s));
  const auto [scenario, resolved] = kairos::load_resolved_scenario(o.scenario_path, overrides);
  const std::vector<double> scales = o.sweep.empty() ? std::vector<double>{o.scale} : kairos::parse_scales(o.sweep);
  const std::vector<std::uint64_t> seeds = o.seeds.empty() ? std::vector<std::uint64_t>{} : kairos::sim::parse_seeds(o.seeds);
  const auto jobs = kairos::sim::plan_batch(o.scenario_path, overrides, resolved, o.out_dir, scales, seeds, !o.sweep.empty());
  const int workers = o.jobs > 0 ? o.jobs : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  spdlog::info("running '{}': {} run(s) of {} followers, {} steps of {} s, {} at a time -> {}", scenario.name, jobs.size(),
               scenario.followers_count(), scenario.time.steps(), scenario.time.dt, std::min<std::size_t>(workers, jobs.size()),
               o.out_dir);
  std::mutex log;
  std::size_t finished = 0;
  auto last = std::chrono::steady_clock::now();
  const auto runs = kairos::sim::run_batch(scenario, jobs, workers, [&](std::size_t) {
    std::lock_guard<std::mutex> lock(log);  // progress by wall time: a line every 2 s
    ++finished;
    if (const auto now = std::chrono::steady_clock::now(); now - last >= std::chrono::seconds(2) && finished < jobs.size()) {
      last = now;
      spdlog::info("{} of {} runs done", finished, jobs.size());
    }
  });
  for (std::size_t i = 0; i < runs.size() && seeds.empty(); ++i)
    spdlog::info("scale {:g}: {}", jobs[i].scale, runs[i]["verdict"].get<std::string>());
  if (!o.no_plots && seeds.empty())  // figures one run at a time (matplotlib); none for a Monte Carlo
    for (const auto& j : jobs)
      if (const auto p = kairos::sim::draw_plots("run", j.out_dir); !p.ok) spdlog::warn("{}", p.message);
  if (!seeds.empty()) {
    const auto stats = kairos::sim::seed_statistics_by_scale(runs, seeds.size());
    write_results(o.out_dir, "montecarlo", {{"seeds", seeds}, {"statistics", stats}, {"runs", runs}}, kairos::sim::seed_table(stats));
    std::fputs(kairos::sim::seed_table(stats).c_str(), stdout);
  } else {
    if (!o.sweep.empty()) {
      write_results(o.out_dir, "sweep", nlohmann::json(runs), kairos::summary_table(runs));
      if (!o.no_plots)
        if (const auto p = kairos::sim::draw_plots("sweep", o.out_dir); !p.ok) spdlog::warn("{}", p.message);
    }
    std::fputs(kairos::summary_table(runs).c_str(), stdout);
  }
  std::printf("results: %s\n", fs::absolute(o.out_dir).c_str());
  if (o.require_deadline)
    for (const auto& r : runs)
      if (!r["deadline_met"].is_boolean() || !r["deadline_met"].get<bool>()) return 3;
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "kairos-sim: runs a Kairos scenario in one process (no DDS) and writes a run directory:\n"
      "  scenario.resolved.yaml  the scenario as run (after --set)\n"
      "  telemetry.csv           one row a step: t, leader, states, commands, attacks, disturbances, chi, weights, residuals\n"
      "  summary.json            entry time into ||chi|| <= residual_radius against the deadline T_p, max|u_c|, critics\n"
      "  *.png                   the paper's figures (python3-matplotlib)\n"
      "With --sweep, one such directory per scale under --out, plus sweep.json, sweep.md and the ||chi(t)|| overlay;\n"
      "with --seeds, one per fault seed and the Monte Carlo table. Runs go on every core (--jobs).\n"
      "Exit status: 0 when every run finished (read deadline_met in the summary), 1 on a bad scenario or I/O error,\n"
      "2 on bad arguments, 3 when --require-deadline is given and a run missed its deadline."};
  SimOptions o;
  app.add_option("--scenario", o.scenario_path, "scenario YAML file (e.g. deploy/scenarios/paper.yaml)")->required();
  app.add_option("--out", o.out_dir, "run directory to write (created if missing)")->required();
  auto* scale_opt = app.add_option("--scale", o.scale,
                                   "initial formation-error scaling S: x_i(0) = x0(0) + h_i + S (x_i(0) - x0(0) - h_i)")
                        ->check(kairos::non_negative("a scaling"));
  app.add_option("--sweep", o.sweep, "comma-separated scales, e.g. 0.5,1,1.5,2,2.5 (one run each)")->excludes(scale_opt);
  app.add_option("--set", o.sets, "override a scenario field, e.g. --set learning.enabled=false (repeatable; a list value such\n"
                 "as faults.events=[...] replaces the whole list of the file, it does not append)");
  app.add_option("--seeds", o.seeds,
                 "Monte Carlo over faults.seed: one run per seed, e.g. 1-100 or 1,2,5-9 (per scale with --sweep), into\n"
                 "<out>/[scale-S/]seed-N/, with montecarlo.json and montecarlo.md: min/p5/p50/p95/max of the entry time,\n"
                 "final ||e||, J and refused samples (no figures)");
  app.add_option("--jobs,-j", o.jobs, "runs at once (default: every core); results do not depend on it")->check(CLI::Range(1, 256));
  app.add_flag("--no-plots", o.no_plots, "do not draw figures");
  app.add_flag("--quiet,-q", o.quiet, "print only the results table");
  app.add_flag("--require-deadline", o.require_deadline, "exit 3 unless every run met its deadline");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  spdlog::set_pattern("kairos-sim: %v");
  if (o.quiet) spdlog::set_level(spdlog::level::warn);

  try {
    return run(o);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "kairos-sim: %s\n", e.what());
    return 2;
  } catch (const kairos::ScenarioError& e) {
    std::fprintf(stderr, "kairos-sim: bad scenario: %s\n", e.what());
    return 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kairos-sim: error: %s\n", e.what());
    return 1;
  }
}
