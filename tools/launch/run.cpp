#include "run.hpp"

#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <thread>

#include "../netns.hpp"
#include "clock_observer.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/files.hpp"
#include "kairos/sim/plots.hpp"
#include "preflight.hpp"
#include "report.hpp"
#include "schedule.hpp"
#include "supervisor.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

namespace kairos::tools {

namespace {

std::string self_dir() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : p.parent_path().string();
}

double unix_now() { return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count(); }

// Watching one run: every 10 ms reap, follow the schedule, restart crashes,
// and stop on a signal, a failure, the plant's end or the wall-time limit.
class RunWatch {
 public:
  RunWatch(const LaunchOptions& o, std::string dir, Supervisor& sup, ProcessSchedule& schedule, const NetnsFabric* fabric,
           ClockObserver* clock, RunOutcome& out, const std::atomic<int>& interrupt)
      : o_(o), dir_(std::move(dir)), sup_(sup), schedule_(schedule), fabric_(fabric), clock_(clock), out_(out), interrupt_(interrupt) {}

  /// Until the run is over; true when a failed startup should be retried.
  bool watch(double wall_limit) {
    const auto t0 = Clock::now();
    Child& plant = *sup_.find("kairos-plant");
    while (sup_.any_running()) {
      sup_.reap();
      if (clock_) run_step_ = clock_->newest_step();
      follow_schedule();
      if (o_.restart_crashed) restart_crashed();
      report_progress(plant);
      if (interrupt_.load() && !out_.interrupted) {
        out_.interrupted = true;
        std::fprintf(stderr, "kairos-launch: interrupted; stopping every process cleanly\n");
        sup_.stop_all(SIGTERM, milliseconds(5000));
        out_.code = 130;
        return false;
      }
      stop_on_failure();
      if (!plant.running && plant.succeeded()) return finish(), false;
      if (std::chrono::duration<double>(Clock::now() - t0).count() > wall_limit) {
        out_.failure = "the run exceeded its wall-time limit of " + std::to_string(std::lround(wall_limit)) + " s (--max-wall)";
        std::fprintf(stderr, "kairos-launch: %s; stopping every process\n", out_.failure.c_str());
        sup_.stop_all(SIGTERM, milliseconds(3000));
        out_.code = 1;
        return false;
      }
      std::this_thread::sleep_for(milliseconds(10));
    }
    // A secure run whose processes never all matched (no step taken: the plant
    // writes telemetry.csv only once every peer is there) may start again.
    return out_.code == 1 && retryable_ && !out_.interrupted && !began();
  }

 private:
  void say(const std::string& text) const {
    if (!o_.quiet) std::fprintf(stderr, "kairos-launch: %s\n", text.c_str());
  }

  // Every 5 s, the plant's latest progress line (a real-time run is otherwise silent).
  void report_progress(const Child& plant) {
    if (o_.quiet || Clock::now() - last_progress_ < std::chrono::seconds(5)) return;
    last_progress_ = Clock::now();
    const std::string line = last_marked(sup_.log_path(plant), "progress: ");
    if (!line.empty() && line != last_line_) say(line);
    last_line_ = line;
  }

  void follow_schedule() {
    auto dead = [&](const std::string& name) {
      const Child* c = sup_.find(name);
      return !c || !c->running;
    };
    for (const auto& a : schedule_.due(run_step_, dead)) {
      Child* c = sup_.find(a.process);
      const std::string at = " at step " + std::to_string(run_step_);
      switch (a.kind) {
        case ScheduledAction::Kind::Kill:
          if (!c) break;
          say("fault: SIGKILL " + c->name + " (pid " + std::to_string(c->pid) + ")" + at);
          sup_.kill_now(*c);
          if (a.agent > 0) keep_checkpoint_at_kill(a.agent);
          break;
        case ScheduledAction::Kind::Restart:
          if (!c) break;
          sup_.restart(*c);
          say("restarted " + c->name + " (scheduled)" + at + ", pid " + std::to_string(c->pid));
          break;
        case ScheduledAction::Kind::CutOff:
        case ScheduledAction::Kind::Reconnect: {
          const bool up = a.kind == ScheduledAction::Kind::Reconnect;
          if (c && fabric_) fabric_->set_link(c->host, up);
          say("partition: " + a.process + (up ? " reconnected" : " cut off") + at);
          break;
        }
      }
    }
  }

  // What the agent had on disk when it died (the restored state is compared with it).
  void keep_checkpoint_at_kill(int agent) const {
    const auto ck = fs::path(dir_) / "checkpoints";
    std::error_code ec;
    fs::copy_file(ck / ("agent-" + std::to_string(agent) + ".json"), ck / ("agent-" + std::to_string(agent) + ".at-kill.json"),
                  fs::copy_options::overwrite_existing, ec);
  }

  void restart_crashed() {
    for (auto& c : sup_.children())
      if (!c.running && c.failed() && c.name.rfind("kairos-agent-", 0) == 0 && WIFSIGNALED(c.status) && c.restarts < o_.max_restarts) {
        out_.events.push_back({{"process", c.name}, {"event", "crashed"}, {"status", c.describe()}, {"step", run_step_}});
        sup_.restart(c);
        say("restarted " + c.name + " (crashed) at step " + std::to_string(run_step_) + ", pid " + std::to_string(c.pid));
        out_.events.back()["restarted_at_step"] = run_step_;
      }
  }

  // A process ending badly: say which and why (with its log's last lines) and
  // stop the rest. So does a service the start waits for that ended before
  // the run began: the plant would wait out its --startup-timeout for it.
  void stop_on_failure() {
    for (auto& c : sup_.children()) {
      const bool start_lost = c.gates_start && !c.running && !began();
      if ((c.failed() || start_lost) && out_.failure.empty()) {
        out_.failure = c.name + " (pid " + std::to_string(c.pid) + ") " + c.describe() +
                       (start_lost ? " before the run began (the plant waits for it at the start)" : "");
        retryable_ = c.timed_out();  // only a peer timeout is worth a new startup; a bad file fails again
        const std::string log = sup_.log_path(c);
        const std::string tail = log_tail(log, 6);
        std::fprintf(stderr, "kairos-launch: %s; stopping the run (see %s)%s\n%s", out_.failure.c_str(), log.c_str(),
                     tail.empty() ? ", its log is empty" : "; its last lines:", tail.c_str());
        sup_.stop_all(SIGTERM, milliseconds(3000));
        out_.code = 1;
      }
    }
  }

  // The plant writes telemetry.csv once every peer is there, before step 0.
  bool began() const { return fs::exists(fs::path(dir_) / "telemetry.csv"); }

  // The plant is done: the others finish on the stop tick; give them a moment.
  void finish() {
    const auto end = Clock::now() + milliseconds(static_cast<long>(o_.step_timeout * 1000) + 2000);
    while (sup_.any_running() && Clock::now() < end) {
      sup_.reap();
      std::this_thread::sleep_for(milliseconds(10));
    }
    for (auto& c : sup_.children())
      if (c.running && !c.service) out_.failure = c.name + " did not exit after the run and was killed";
    sup_.let_services_end(milliseconds(5000));  // the recorder: once the run's writers are gone
    sup_.stop_all(SIGKILL, milliseconds(0));
    for (auto& c : sup_.children())
      if (c.failed() && out_.failure.empty()) out_.failure = c.name + " " + c.describe();
    if (!out_.failure.empty()) out_.code = 1;
  }

  const LaunchOptions& o_;
  std::string dir_;
  Supervisor& sup_;
  ProcessSchedule& schedule_;
  const NetnsFabric* fabric_;
  ClockObserver* clock_;
  RunOutcome& out_;
  const std::atomic<int>& interrupt_;
  long run_step_ = -1;
  bool retryable_ = false;
  Clock::time_point last_progress_ = Clock::now();
  std::string last_line_;
};

// A recording of an earlier run or startup attempt (kairos-record never overwrites one).
void remove_recording(const std::string& dir) {
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(recording_path(dir) + suffix);
}

// The run directory before a run: the resolved scenario in, old results out.
std::string prepare_run_dir(const std::string& dir, const std::string& resolved) {
  fs::create_directories(fs::path(dir) / "logs");
  const std::string scenario_file = (fs::path(dir) / "scenario.resolved.yaml").string();
  write_atomically(scenario_file, resolved);
  for (const char* f : {"summary.json", "attacker.json", "telemetry.csv"}) fs::remove(fs::path(dir) / f);
  remove_recording(dir);
  return scenario_file;
}

std::vector<Partition> partitions_of(const LaunchOptions& o, const std::vector<Child>& children) {
  std::vector<Partition> out;
  for (const auto& text : o.partitions) {
    Partition p = parse_partition(text);
    bool known = false;
    for (const auto& c : children) known = known || (c.name == p.name && c.host >= 0);
    if (!known) throw std::invalid_argument("--partition '" + text + "': no process " + p.name + " in namespace mode");
    out.push_back(p);
  }
  return out;
}

// One line on the recording; a warning when it is not complete.
void say_what_was_recorded(const nlohmann::json& rec, bool quiet) {
  const std::string file = rec.value("file", std::string("?"));
  if (rec.value("complete", false)) {
    if (!quiet)
      std::fprintf(stderr, "kairos-launch: recorded %lld samples on %zu topics in %s\n", rec.value("samples", 0LL),
                   rec.contains("topics") ? rec["topics"].size() : std::size_t{0}, file.c_str());
    return;
  }
  std::string why = rec.contains("error") ? rec["error"].get<std::string>() : "";
  if (why.empty() && rec.value("recorder", std::string()) != "exit 0") why = "kairos-record " + rec.value("recorder", std::string("?"));
  if (why.empty()) why = "at least " + std::to_string(rec.value("missed_at_least", 0LL)) + " samples the run's links accepted are missing";
  std::fprintf(stderr, "kairos-launch: warning: the recording %s is not complete: %s (summary.json \"recording\")\n", file.c_str(),
               why.c_str());
}

}  // namespace

RunResult launch_one(const LaunchOptions& o, const Scenario& scenario, const std::string& resolved, double scale,
                     const std::string& dir, unsigned long long run_id, const std::atomic<int>& interrupt) {
  const std::string scenario_file = prepare_run_dir(dir, resolved);
  RunOutcome out;
  out.security_dir = prepare_security(o, scenario, dir);
  auto children = plan_processes(o, scenario, o.bin_dir.empty() ? self_dir() : o.bin_dir, scenario_file, dir, scale, run_id,
                                 out.security_dir);
  const bool gated_recorder =
      o.record && add_recorder(children, o, scenario, o.bin_dir.empty() ? self_dir() : o.bin_dir, dir, run_id, out.security_dir);
  if (o.discovery == "multicast" && children.size() > 40)
    std::fprintf(stderr,
                 "kairos-launch: note: %zu processes with multicast discovery: every pair of participants exchanges "
                 "announcements, liveliness and heartbeats, which grows as the square of the run (64 followers: 1.3 "
                 "steps/s and 60 s to start on 2 cores, against 23 steps/s and 7 s with --discovery server; "
                 "docs/deploy.md)\n",
                 children.size());
  std::unique_ptr<NetnsFabric> fabric;  // namespace mode: one namespace per process, a bridge between them
  if (o.isolation == "netns") {
    char tag[16];
    std::snprintf(tag, sizeof tag, "%06llx", run_id % 0xFFFFFFULL);
    if (const auto left = NetnsFabric::leftovers(); !left.empty())
      std::fprintf(stderr,
                   "kairos-launch: note: %zu kairos-* network namespace(s) exist already: another run's, or left by a "
                   "launcher that was SIGKILLed (kairos-launch --cleanup-netns deletes them all; stop other runs first)\n",
                   left.size());
    fabric = std::make_unique<NetnsFabric>(tag, static_cast<int>(children.size()));
    for (std::size_t i = 0; i < children.size(); ++i) children[i].host = static_cast<int>(i);
  }
  const std::string transport = o.discovery == "server" ? add_discovery_server(children, dir, run_id, fabric != nullptr) : o.transport;
  ProcessSchedule schedule(scenario.faults.process, partitions_of(o, children), scenario.time.dt);
  const bool clock_observer = !schedule.empty() || o.restart_crashed;  // made below, once the processes run
  // The gated recorder's clock reader is the plant's signal that every writer
  // is heard; the observer's counts too, so both are waited for.
  if (gated_recorder) wait_for_clock_readers(children, 1 + (clock_observer ? 1 : 0));
  Supervisor sup(std::move(children), (fs::path(dir) / "logs").string(), fabric.get());

  const auto t0 = Clock::now();
  out.start_unix_s = unix_now();
  // With DDS-Security the processes start 150 ms apart: Fast DDS 2.9 sometimes
  // leaves a pair of participants that authenticate at the same moment
  // without key material for good (docs/security.md); spacing them out made
  // that rarer, and a startup that fails this way is retried.
  const auto spacing = milliseconds(out.security_dir.empty() ? 0 : 150);
  sup.spawn_all(spacing);
  if (!o.quiet)
    std::fprintf(stderr, "kairos-launch: run %llu, %zu processes (%s, %s), logs in %s/logs\n", run_id, sup.children().size(),
                 o.mode.c_str(), o.transport.c_str(), dir.c_str());
  std::unique_ptr<ClockObserver> clock;  // process faults and crash restarts follow the run's clock
  if (clock_observer)
    clock = std::make_unique<ClockObserver>(
        dds::tool_participant_options(o.domain, "kairos-launch", transport, dds::topics::run_partition(run_id), out.security_dir),
        fabric.get(), run_id);

  const int attempts = out.security_dir.empty() ? 1 : o.startup_attempts;
  // Counted from the first start: every startup attempt may use its whole timeout.
  const double wall_limit = o.max_wall > 0 ? o.max_wall
                                           : attempts * o.startup_timeout + 60.0 +
                                                 (o.mode == "realtime" ? 2.0 : 30.0) * scenario.time.horizon;
  RunWatch watch(o, dir, sup, schedule, fabric.get(), clock.get(), out, interrupt);
  for (int attempt = 1; watch.watch(wall_limit) && attempt < attempts; ++attempt) {
    std::fprintf(stderr, "kairos-launch: startup attempt %d of %d failed (%s); starting every process again\n", attempt, attempts,
                 out.failure.c_str());
    out.events.push_back({{"process", "all"}, {"event", "startup retried"}, {"attempt", attempt}, {"failure", out.failure}});
    sup.reset_for_attempt(attempt);
    remove_recording(dir);
    out.failure.clear();
    out.code = 0;
    sup.spawn_all(spacing);
  }
  sup.stop_all(SIGTERM, milliseconds(2000));  // the Discovery Server, and anything left
  clock.reset();
  out.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();

  RunResult r{out.code, finish_summary(o, dir, sup.children(), schedule, out)};
  if (r.summary.contains("recording")) say_what_was_recorded(r.summary["recording"], o.quiet);
  if (out.code == 0 && !o.no_plots) {
    const auto p = sim::draw_plots("run", dir);
    if (!p.ok) std::fprintf(stderr, "kairos-launch: %s\n", p.message.c_str());
  }
  return r;
}

}  // namespace kairos::tools
