#pragma once
// What the Kairos processes (kairos-plant, -leader, -agent, -attacker) share:
// their command-line options, the scenario they load, their participant,
// clean shutdown on SIGINT/SIGTERM, and exit codes.
#include <atomic>
#include <chrono>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "kairos/dds/participant.hpp"
#include "kairos/dds/step_protocol.hpp"
#include "kairos/scenario.hpp"

// Declared, not included: CLI11 is header-only and costs about 9-13 s of
// compile time per translation unit; only the files that declare options
// include <CLI/CLI.hpp>.
namespace CLI {
class App;
}  // namespace CLI

namespace kairos::dds {

enum ExitCode : int {
  kExitOk = 0,
  kExitBadScenario = 1,
  kExitUsage = 2,
  kExitSecurity = 3,     ///< a security file is missing, expired or tampered with
  kExitPeerTimeout = 4,  ///< a peer did not answer within its timeout
  kExitTransport = 5,    ///< DDS could not be set up
  kExitFailure = 6,      ///< any other error
  kExitInterrupted = 130,
};

struct ProcessOptions {
  std::string scenario;
  std::vector<std::string> sets;
  std::string run_dir = ".";
  int domain = 0;
  unsigned long long run_id = 1;
  double scale = 1.0;
  std::string mode = "lockstep";  ///< lockstep | realtime
  std::string transport = "default";
  double startup_timeout_s = 30.0;
  double step_timeout_s = 10.0;
  /// --security DIR: DDS-Security on with the artifacts in DIR; "off" forces
  /// it off. Empty: on when the scenario says security: enabled, with the
  /// artifacts in <run-dir>/security.
  std::string security;
  /// Filled by load_process_scenario: the artifacts directory, empty = off.
  std::string security_dir;
  /// Filled by load_process_scenario: the run's processes (N followers + 3),
  /// which sets the discovery announcement period (announcement_period_for).
  int run_processes = 0;
  /// --renew-participant-after: secure runs only (step_protocol.hpp, startup_wait); 0 = never.
  double renew_participant_after_s = 5.0;
  /// --realtime-priority: SCHED_FIFO priority with memory locked; 0 = normal scheduling.
  int realtime_priority = 0;
  /// --settled-priority: the SCHED_FIFO priority of every thread once the run
  /// is under way (follow_clock: kSettleAfterS of ticks); 0 = keep realtime_priority.
  int settled_priority = 0;
  /// Set by the process before process_main: it follows the clock
  /// (kairos-leader, kairos-attacker), so it takes --settled-priority. Any
  /// other process has no such option (CLI11 refuses it, not ignores it).
  bool follows_clock = false;
};

/// How long a clock follower (kairos-leader, kairos-attacker) keeps
/// --realtime-priority before taking --settled-priority [s of run time]: the
/// start-up, when every process begins stepping and a process one level
/// below the agents got no core for its first periods.
inline constexpr double kSettleAfterS = 0.5;

void add_process_options(CLI::App& app, ProcessOptions& o);
/// --realtime-priority: SCHED_FIFO at `priority` and mlockall for the whole
/// process (call before any thread starts); throws UsageError saying why
/// when the system refuses. 0: nothing.
void apply_realtime_priority(int priority);
/// Why this host would refuse apply_realtime_priority(priority) now ("" when
/// it would not): a forked child tries SCHED_FIFO and mlockall and reports,
/// so the caller's own scheduling and memory are untouched. Call it before
/// any thread starts (fork). kairos-launch's --realtime-priority auto.
std::string realtime_priority_refused(int priority);
/// --settled-priority: moves every thread of the process (Fast DDS's
/// included) to SCHED_FIFO at `priority`; false, with a warning naming the
/// thread, when one refused. Lowering needs no privilege.
bool settle_realtime_priority(int priority);
/// Loads the scenario with the --set overrides and decides whether security
/// is on (o.security_dir).
Scenario load_process_scenario(ProcessOptions& o);
/// The SPDP announcement period of a run's process [s]: 0.1 s, so that a
/// restarted or late process is found within 0.1 s (Fast DDS 2.9 can miss
/// the one directed announcement, participant.hpp), but never less than
/// (processes - 1) / 100 s, capped at 1 s. Each announcement goes to every
/// known participant, so all of them together send (processes - 1) /
/// period of them a second to each process: at most ~100. With 35 processes
/// at 0.1 s that was 12 000 packets a second on the machine, and lockstep
/// ran at 19-20 steps/s against 34-38 at 1 s (docs/deploy.md).
double announcement_period_for(int run_processes);
/// `identity` is the process's security identity (plant, leader, agent-<i>,
/// attacker, observer), used only when security is on.
ParticipantOptions participant_options(const ProcessOptions& o, const std::string& name, const std::string& identity);

/// The participant of a tool that watches or probes a run without being one
/// of its processes (kairos-echo, kairos-intruder, the launcher's clock
/// observer). `transport` as for --transport; `security_dir` empty = off.
ParticipantOptions tool_participant_options(int domain, const std::string& name, const std::string& transport,
                                            const std::string& partition, const std::string& security_dir = "",
                                            const std::string& identity = "observer");

/// The end of a run process's output: waits up to kEndOfRunAcknowledgment
/// until every matched reliable reader acknowledged every writer of
/// `participant` (a writer deleted early takes unacknowledged samples with
/// it), and warns, naming `what` was written, when one did not.
void acknowledge_before_leaving(Participant& participant, const std::string& what);

/// The end of a run process: returns `code` from main, or, when a
/// participant left quietly (ParticipantOptions::leave_quietly), flushes the
/// log and stdio and ends the process at once with `code` (std::_Exit), so
/// that no static destructor disposes the participant. process_main calls it.
int end_process(int code);

/// SIGINT and SIGTERM set the flag (and nothing else).
void install_stop_handlers();
const std::atomic<bool>& stop_requested();

/// The step protocol's waits (step_protocol.hpp) on a participant: woken by
/// its listeners, ended by SIGINT/SIGTERM.
class ParticipantWaiter final : public StepWaiter {
 public:
  explicit ParticipantWaiter(Participant& participant) : participant_(participant) {}
  Clock::time_point now() const override { return Clock::now(); }
  bool wait_until(const std::function<bool()>& ready, Clock::time_point deadline) override {
    return participant_.wait_until(ready, deadline, &dds::stop_requested());
  }
  bool stop_requested() const override { return dds::stop_requested().load(); }
  /// Sleeps in slices of at most 50 ms, so a stop ends it soon.
  void sleep_until(Clock::time_point deadline) override;

 private:
  Participant& participant_;
};

/// --renew-participant-after when security is on (load_process_scenario
/// decided it), else 0: an open bus has no handshake to renew.
inline double renew_participant_after(const ProcessOptions& o) {
  return o.security_dir.empty() ? 0.0 : o.renew_participant_after_s;
}

/// A process's startup with participant renewal (startup_wait): runs
/// `attempt(started, renewals)`, which creates the participant and its
/// endpoints and runs, and runs it again with a new participant each time
/// it throws ParticipantStalled (logged with `who`'s reason). `started` is
/// when the first attempt began; `renewals` how many participants came before.
int run_renewing_participant(const std::string& who, const std::function<int(Clock::time_point started, int renewals)>& attempt);
/// What each renewal's log line says (kairos-launch counts them per process
/// in summary.json's processes[].participant_renewals).
inline constexpr const char* kParticipantRenewedLog = "creates its participant again";

/// The timeouts of the step protocol, from --startup-timeout and --step-timeout.
inline StepTimeouts step_timeouts(const ProcessOptions& o) {
  StepTimeouts t;
  t.step_s = o.step_timeout_s;
  t.startup_s = o.startup_timeout_s;
  return t;
}

/// Parses arguments and runs `body`, turning exceptions into a message on
/// stderr and an exit code (a PeerTimeout thrown because SIGINT or SIGTERM
/// stopped the wait for peers: kExitInterrupted, as a stop under way).
int process_main(const std::string& description, int argc, char** argv, ProcessOptions& options,
                 const std::function<void(CLI::App&)>& extra_options, const std::function<int()>& body);

}  // namespace kairos::dds
