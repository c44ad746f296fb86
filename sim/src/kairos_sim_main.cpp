// kairos-sim: the paper's method in one process, no DDS.
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "kairos/cli.hpp"
#include "kairos/scenario.hpp"
#include "kairos/sim/plots.hpp"
#include "kairos/files.hpp"
#include "kairos/sim/run.hpp"
#include "kairos/summary.hpp"

namespace fs = std::filesystem;
using kairos::Override;

namespace {

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "kairos-sim: runs a Kairos scenario in one process (no DDS) and writes a run directory:\n"
      "  scenario.resolved.yaml  the scenario as run (after --set)\n"
      "  telemetry.csv           one row a step: t, leader, states, commands, attacks, disturbances, chi, weights, residuals\n"
      "  summary.json            entry time into ||chi|| <= residual_radius against the deadline T_p, max|u_c|, critics\n"
      "  *.png                   the paper's figures (python3-matplotlib)\n"
      "With --sweep, one such directory per scale under --out, plus sweep.json, sweep.md and the ||chi(t)|| overlay.\n"
      "Exit status: 0 when every run finished (read deadline_met in the summary), 1 on a bad scenario or I/O error,\n"
      "2 on bad arguments, 3 when --require-deadline is given and a run missed its deadline."};
  std::string scenario_path, out_dir, sweep;
  double scale = 1.0;
  std::vector<std::string> sets;
  bool no_plots = false, quiet = false, require_deadline = false;
  app.add_option("--scenario", scenario_path, "scenario YAML file (e.g. deploy/scenarios/paper.yaml)")->required();
  app.add_option("--out", out_dir, "run directory to write (created if missing)")->required();
  auto* scale_opt = app.add_option("--scale", scale,
                                   "initial formation-error scaling S: x_i(0) = x0(0) + h_i + S (x_i(0) - x0(0) - h_i)")
                        ->check(kairos::non_negative("a scaling"));
  app.add_option("--sweep", sweep, "comma-separated scales, e.g. 0.5,1,1.5,2,2.5 (one run each)")->excludes(scale_opt);
  app.add_option("--set", sets, "override a scenario field, e.g. --set learning.enabled=false (repeatable; a list value such\n"
                 "as faults.events=[...] replaces the whole list of the file, it does not append)");
  app.add_flag("--no-plots", no_plots, "do not draw figures");
  app.add_flag("--quiet,-q", quiet, "print only the results table");
  app.add_flag("--require-deadline", require_deadline, "exit 3 unless every run met its deadline");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  spdlog::set_pattern("kairos-sim: %v");
  if (quiet) spdlog::set_level(spdlog::level::warn);

  try {
    std::vector<Override> overrides;
    for (const auto& s : sets) overrides.push_back(kairos::parse_override(s));
    const kairos::Scenario scenario = kairos::load_scenario(scenario_path, overrides);
    const std::string resolved = kairos::resolved_scenario_yaml(scenario_path, overrides);
    std::vector<double> scales = sweep.empty() ? std::vector<double>{scale} : kairos::parse_scales(sweep);

    std::vector<nlohmann::json> runs;
    for (double s : scales) {
      kairos::sim::RunOptions o;
      o.out_dir = sweep.empty() ? out_dir : (fs::path(out_dir) / kairos::scale_dir_name(s)).string();
      o.resolved_yaml = resolved;
      if (!quiet)  // by wall time: a line every 2 s, none for a short run
        o.progress = [s, last = std::chrono::steady_clock::now()](double f) mutable {
          const auto now = std::chrono::steady_clock::now();
          if (f <= 0 || f >= 1 || now - last < std::chrono::seconds(2)) return;
          last = now;
          spdlog::info("scale {:g}: {:3.0f} %", s, 100 * f);
        };
      spdlog::info("running '{}' at scale {:g}: {} followers, {} steps of {} s -> {}", scenario.name, s,
                   scenario.followers_count(), scenario.time.steps(), scenario.time.dt, o.out_dir);
      auto summary = kairos::sim::run_to_directory(scenario, s, o);
      spdlog::info("scale {:g}: {}", s, summary["verdict"].get<std::string>());
      if (!no_plots) {
        const auto p = kairos::sim::draw_plots("run", o.out_dir);
        if (!p.ok) spdlog::warn("{}", p.message);
      }
      runs.push_back(std::move(summary));
    }
    if (!sweep.empty()) {
      nlohmann::json j = nlohmann::json::array();
      for (const auto& r : runs) j.push_back(r);
      std::ofstream(fs::path(out_dir) / "sweep.json") << j.dump(2) << "\n";
      kairos::write_atomically((fs::path(out_dir) / "sweep.md").string(), kairos::summary_table(runs));
      if (!no_plots) {
        const auto p = kairos::sim::draw_plots("sweep", out_dir);
        if (!p.ok) spdlog::warn("{}", p.message);
      }
    }
    std::fputs(kairos::summary_table(runs).c_str(), stdout);
    std::printf("results: %s\n", fs::absolute(out_dir).c_str());
    if (require_deadline)
      for (const auto& r : runs)
        if (!r["deadline_met"].is_boolean() || !r["deadline_met"].get<bool>()) return 3;
    return 0;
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
