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

/// What a --record run's recording holds, for summary.json's "recording":
/// the file, the recorder's exit status, samples and distinct steps per
/// recorded topic, and per topic the most steps any of the run's links
/// accepted (`summary`'s plant_links and agents[].bus.links). Every step a
/// link accepted was on the bus, so a topic with fewer distinct steps than
/// that missed at least the difference ("missed_at_least"); "complete" when
/// the recorder ended well and no topic missed any. Never throws: a file that
/// cannot be read is reported as such.
nlohmann::json recording_report(const std::string& file, const nlohmann::json& summary, const Child& recorder);

/// How often process `name` created its participant again at startup
/// (run_renewing_participant, kairos/dds/process.hpp): the renewal lines of
/// its logs in `log_dir`, <name>.log and every <name>.restart-<n>.log.
/// A missing log counts 0.
long participant_renewals(const std::string& log_dir, const std::string& name);

/// Reads <dir>/summary.json (or starts from {}), adds the launcher's fields
/// (docs/outputs.md) and writes it back atomically. Returns it.
nlohmann::json finish_summary(const LaunchOptions& o, const std::string& dir, const std::vector<Child>& children,
                              const ProcessSchedule& schedule, const RunOutcome& outcome);

}  // namespace kairos::tools
