#pragma once
// kairos-launch's command line: the options, their --help, and the checks
// of combinations CLI11 cannot express.
#include <string>
#include <vector>

namespace CLI {
class App;  // <CLI/CLI.hpp> where the options are declared (options.cpp)
}  // namespace CLI

namespace kairos::tools {

struct LaunchOptions {
  std::string scenario, out, mode = "lockstep", transport = "default", bin_dir, sweep;
  std::vector<std::string> sets;
  double scale = 1.0;
  int domain = 0;
  unsigned long long run_id = 0;
  double startup_timeout = 30, step_timeout = 10, max_wall = 0;
  bool no_plots = false, quiet = false, restart_crashed = false;
  std::string isolation = "none", discovery = "multicast";
  std::vector<std::string> partitions;  ///< NAME:FROM:TO
  std::string emit, image = "kairos:latest";
  int max_restarts = 3;
  bool secure = false;        ///< --secure: DDS-Security on whatever the scenario says
  std::string security_dir;   ///< --security DIR: existing artifacts (default: made in <run-dir>/security)
  std::string make_security;  ///< --make-security DIR: make the artifacts and exit
  int valid_days = 30;
  int startup_attempts = 5;  ///< secure runs: startups that never matched are retried
  int realtime_priority = 0;  ///< every process under SCHED_FIFO at this priority (0: normal), resolved
  /// --realtime-priority as given: a number 0-99, or "auto" (the default):
  /// kDefaultRealtimePriority in real time where the host allows it, else
  /// normal scheduling with a warning; 0 in lockstep (resolve_realtime_priority).
  std::string realtime_priority_choice = "auto";
  bool record = false;                     ///< --record: kairos-record beside the run, into <run-dir>/bus.sqlite
  std::vector<std::string> record_topics;  ///< --record-topics: shell patterns (default: every topic)
};

/// --realtime-priority auto in real time: the priority of ros2_control's
/// controller manager, whose default is also to take SCHED_FIFO when it can.
/// Measured here (docs/benchmarks.md): command latency p99 1.11-1.29 ms at
/// priority 50 against 1.68-1.86 ms under normal scheduling, quiet host.
inline constexpr int kDefaultRealtimePriority = 50;

/// Declares every option on `app` (with its help text).
void add_launch_options(CLI::App& app, LaunchOptions& o);

/// What is wrong with a parsed combination ("" when nothing): --out missing,
/// netns with shared memory, --partition without netns, netns without root
/// (`is_root`).
std::string invalid_combination(const LaunchOptions& o, bool is_root);

/// Sets o.realtime_priority from o.realtime_priority_choice: a number as
/// given; "auto": 0 in lockstep, and in real time kDefaultRealtimePriority
/// unless `refused(priority)` gives a reason, which is then returned (the
/// run goes on under normal scheduling). "" when nothing was refused.
template <typename Refused>
std::string resolve_realtime_priority(LaunchOptions& o, Refused&& refused) {
  if (o.realtime_priority_choice != "auto") {
    o.realtime_priority = std::stoi(o.realtime_priority_choice);
    return "";
  }
  o.realtime_priority = 0;
  if (o.mode != "realtime") return "";
  const std::string why = refused(kDefaultRealtimePriority);
  if (why.empty()) o.realtime_priority = kDefaultRealtimePriority;
  return why;
}
/// The same, asking this host (dds::realtime_priority_refused; before any
/// thread starts) and warning on stderr when it refused.
void resolve_realtime_priority(LaunchOptions& o);

}  // namespace kairos::tools
