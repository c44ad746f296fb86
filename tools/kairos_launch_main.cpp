// kairos-launch: starts every process of a scenario on this host, watches
// them, and leaves the same run directory as kairos-sim.
//
// Its parts (tools/launch/): options (the command line), preflight (security,
// the processes' command lines, the Discovery Server), supervisor (spawn,
// watch, restart), schedule (process faults and partitions on run time),
// clock_observer (the run's clock), run (one run, start to summary) and
// report (the launcher's part of summary.json).
//
// Process faults (scenario faults.events with kind: kill): the launcher
// follows the plant's clock through an observer participant (best effort,
// it never slows the run) and SIGKILLs the named process when the run
// reaches `at`; with restart_after it starts it again when the run reaches
// at + restart_after (an agent with --resume, from its checkpoint). With
// --restart-crashed an agent that dies unexpectedly is restarted the same way.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "emit.hpp"
#include "kairos/files.hpp"
#include "kairos/scenario.hpp"
#include "kairos/security/artifacts.hpp"
#include "kairos/sim/plots.hpp"
#include "kairos/summary.hpp"
#include "launch/options.hpp"
#include "launch/preflight.hpp"
#include "launch/run.hpp"

namespace fs = std::filesystem;
using namespace kairos::tools;

namespace {

std::atomic<int> g_signal{0};
extern "C" void on_signal(int s) { g_signal.store(s); }

int make_security(const LaunchOptions& o, const kairos::Scenario& scenario) {
  kairos::security::MakeOptions mo;
  mo.valid_days = o.valid_days;
  for (const auto& f : kairos::security::make_artifacts(scenario, o.make_security, mo)) std::printf("wrote %s\n", f.c_str());
  std::printf("security artifacts for %d followers in %s (CA keys in %s/ca: keep them off the hosts)\n", scenario.followers_count(),
              o.make_security.c_str(), o.make_security.c_str());
  return 0;
}

int emit(const LaunchOptions& o, const kairos::Scenario& scenario, const std::string& resolved) {
  EmitOptions eo;
  eo.kind = o.emit;
  eo.image = o.image;
  eo.discovery = o.discovery;
  eo.run_id = o.run_id ? o.run_id : 1;
  eo.domain = o.domain;
  eo.mode = o.mode;
  eo.scale = o.scale;
  eo.secure = security_on(o, scenario);
  eo.valid_days = o.valid_days;
  for (const auto& f : emit_deployment(scenario, resolved, eo, o.out)) std::printf("wrote %s\n", f.c_str());
  return 0;
}

// One run, or one per scale of --sweep; prints the results table.
int run_all(const LaunchOptions& o, const kairos::Scenario& scenario, const std::string& resolved) {
  const std::vector<double> scales = o.sweep.empty() ? std::vector<double>{o.scale} : kairos::parse_scales(o.sweep);
  std::mt19937_64 rng(std::random_device{}());
  int worst = 0;
  std::vector<nlohmann::json> results;
  for (double s : scales) {
    const std::string dir = o.sweep.empty() ? o.out : (fs::path(o.out) / kairos::scale_dir_name(s)).string();
    unsigned long long id = o.run_id ? o.run_id : (rng() >> 1) | 1ULL;
    if (o.run_id && !o.sweep.empty()) id = o.run_id + results.size();
    auto r = launch_one(o, scenario, resolved, s, dir, id, g_signal);
    if (r.code != 0) worst = r.code;
    results.push_back(r.summary);
    if (r.code == 130) break;
  }
  std::fputs(kairos::summary_table(results).c_str(), stdout);
  if (!o.sweep.empty()) {
    kairos::write_atomically((fs::path(o.out) / "sweep.json").string(), nlohmann::json(results).dump(2) + "\n");
    kairos::write_atomically((fs::path(o.out) / "sweep.md").string(), kairos::summary_table(results));
    if (!o.no_plots && worst == 0) kairos::sim::draw_plots("sweep", o.out);
  }
  std::printf("results: %s\n", fs::absolute(o.out).c_str());
  return worst;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "kairos-launch: runs a Kairos scenario distributed, one process per agent (kairos-plant, kairos-leader,\n"
      "kairos-attacker when the scenario has attacks, kairos-agent --id i for every follower), all on this host,\n"
      "talking only over Fast DDS. It watches them: when one dies unexpectedly the rest are stopped, the run\n"
      "directory says which and why, and the exit status is 1. Ctrl-C stops every process cleanly (exit 130).\n"
      "The run directory is the one kairos-sim writes (telemetry.csv, summary.json, figures) plus logs/ with\n"
      "one log per process, and summary.json adds mode, transport and processes (name, pid, exit status).\n"
      "Two runs at once do not see each other: each has its own run id (a DDS partition)."};
  LaunchOptions o;
  add_launch_options(app, o);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (const auto why = invalid_combination(o, geteuid() == 0); !why.empty()) {
    std::fprintf(stderr, "kairos-launch: %s\nRun with --help for more information.\n", why.c_str());
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) sigaction(sig, &sa, nullptr);  // SIGHUP: a closed terminal
  signal(SIGPIPE, SIG_IGN);  // a gone reader of our output must not kill us before the cleanup (it.netns)

  try {
    std::vector<kairos::Override> ov;
    for (const auto& s : o.sets) ov.push_back(kairos::parse_override(s));
    // --secure / --security: the run's resolved scenario says so too, so that kairos-sim
    // on scenario.resolved.yaml reproduces it (spoofing refused).
    if (o.secure || !o.security_dir.empty()) ov.push_back(kairos::parse_override("security=enabled"));
    const auto scenario = kairos::load_scenario(o.scenario, ov);
    // A secure startup that fails does so for good (docs/security.md): give up on an attempt sooner.
    if (app.count("--startup-timeout") == 0 && security_on(o, scenario)) o.startup_timeout = 15;
    const std::string resolved = kairos::resolved_scenario_yaml(o.scenario, ov);
    if (!o.make_security.empty()) return make_security(o, scenario);
    if (!o.emit.empty()) return emit(o, scenario, resolved);
    resolve_realtime_priority(o);
    return run_all(o, scenario, resolved);
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "kairos-launch: %s\n", e.what());
    return 2;
  } catch (const kairos::ScenarioError& e) {
    std::fprintf(stderr, "kairos-launch: bad scenario: %s\n", e.what());
    return 1;
  } catch (const kairos::security::SecurityError& e) {
    std::fprintf(stderr, "kairos-launch: security: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kairos-launch: error: %s\n", e.what());
    return 1;
  }
}
