#include "kairos/dds/process.hpp"

#include <spdlog/spdlog.h>

#include <sched.h>
#include <sys/mman.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "kairos/dds/topics.hpp"
#include "kairos/cli.hpp"
#include "kairos/files.hpp"

namespace kairos::dds {
namespace {
std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop.store(true); }
}  // namespace

void add_process_options(CLI::App& app, ProcessOptions& o) {
  app.add_option("--scenario", o.scenario, "scenario YAML file")->required();
  app.add_option("--set", o.sets, "override a scenario field, key=value (repeatable; a list value replaces the whole list)");
  app.add_option("--run-dir", o.run_dir, "run directory (logs, telemetry, summary)")->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--run-id", o.run_id, "run id: the DDS partition kairos.<id> and the stamp every message carries")
      ->capture_default_str();
  app.add_option("--scale", o.scale, "initial formation-error scaling S")->check(kairos::non_negative("a scaling"))->capture_default_str();
  app.add_option("--mode", o.mode, "lockstep (plant waits for every command) or realtime (plant paced by a clock)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))
      ->capture_default_str();
  app.add_option("--transport", o.transport,
                 "Fast DDS profile: default (UDP only), udp, shm (shared memory + UDP), discovery-client, or an XML file")
      ->capture_default_str();
  app.add_option("--startup-timeout", o.startup_timeout_s, "seconds to wait for every peer to appear")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--step-timeout", o.step_timeout_s, "seconds to wait for a peer's message within a step")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--security", o.security,
                 "DDS-Security: DIR with the artifacts (kairos-launch --make-security DIR makes them), or off.\n"
                 "Default: on when the scenario says security: enabled, with DIR = <run-dir>/security");
  app.add_option("--renew-participant-after", o.renew_participant_after_s,
                 "secure runs: when peers are still missing after this many seconds (plus 0-2.25 s by the\n"
                 "process's rank, so that two peers do not renew at once), create the participant again\n"
                 "(Fast DDS 2.9 can leave a pair unauthenticated for good; docs/security.md), at most 3 times\n"
                 "and while --startup-timeout leaves the new one as long again. kairos-plant never renews\n"
                 "(its peers do). 0: never")
      ->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--realtime-priority", o.realtime_priority,
                 "run under SCHED_FIFO at this priority (1-99, every thread, DDS's included) with memory locked\n"
                 "(mlockall), so that other load on the host cannot delay a step; needs root or CAP_SYS_NICE and\n"
                 "CAP_IPC_LOCK, refused with a message otherwise. 0: the normal scheduler")
      ->check(CLI::Range(0, 99))->capture_default_str();
  if (o.follows_clock)
    app.add_option("--settled-priority", o.settled_priority,
                   "with --realtime-priority: the SCHED_FIFO priority every thread takes once the run is under way\n"
                   "(0.5 s of clock ticks); kairos-launch gives it one below the agents', so that this process does\n"
                   "not take a core while the agents compute a step. 0: keep it")
        ->check(CLI::Range(0, 99))->capture_default_str();
}

int run_renewing_participant(const std::string& who, const std::function<int(Clock::time_point, int)>& attempt) {
  const auto started = Clock::now();
  for (int renewals = 0;; ++renewals) {
    try {
      return attempt(started, renewals);
    } catch (const ParticipantStalled& e) {
      spdlog::warn("{}; {} {} (renewal {}: a secure startup can leave a pair of participants unauthenticated for good, "
                   "docs/security.md)", e.what(), who, kParticipantRenewedLog, renewals + 1);
    }
  }
}

namespace {
// SCHED_FIFO at `priority` and mlockall(MCL_CURRENT | MCL_FUTURE) for this
// process: "" when both were taken, else why not (and the process is back
// under normal scheduling). apply_realtime_priority and its probe.
std::string take_realtime_priority(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  if (sched_setscheduler(0, SCHED_FIFO, &p) != 0)
    return std::string("SCHED_FIFO refused: ") + std::strerror(errno) +
           " (needs root, or CAP_SYS_NICE and an RLIMIT_RTPRIO of at least " + std::to_string(priority) + ")";
  if (mlockall(MCL_CURRENT | MCL_FUTURE) != 0) {
    const std::string why = std::string("memory locking refused (mlockall): ") + std::strerror(errno) + " (needs root or CAP_IPC_LOCK)";
    sched_param normal{};
    sched_setscheduler(0, SCHED_OTHER, &normal);
    return why;
  }
  return "";
}
}  // namespace

void apply_realtime_priority(int priority) {
  if (priority <= 0) return;
  // Before any thread exists: Fast DDS's threads inherit the policy.
  if (const std::string why = take_realtime_priority(priority); !why.empty())
    throw UsageError("--realtime-priority " + std::to_string(priority) + ": " + why);
  spdlog::info("SCHED_FIFO priority {}, memory locked", priority);
}

std::string realtime_priority_refused(int priority) {
  int pipe_fd[2];
  if (pipe(pipe_fd) != 0) return std::string("cannot test it: pipe: ") + std::strerror(errno);
  const pid_t child = fork();
  if (child < 0) {
    const std::string why = std::strerror(errno);
    close(pipe_fd[0]), close(pipe_fd[1]);
    return "cannot test it: fork: " + why;
  }
  if (child == 0) {  // the probe: takes the priority in a throwaway process, its reason down the pipe
    close(pipe_fd[0]);
    const std::string why = take_realtime_priority(priority);
    const ssize_t n = write(pipe_fd[1], why.data(), why.size());
    _exit(n == static_cast<ssize_t>(why.size()) ? 0 : 1);
  }
  close(pipe_fd[1]);
  std::string why;
  char buf[256];
  for (ssize_t n; (n = read(pipe_fd[0], buf, sizeof buf)) != 0;) {
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) break;
    why.append(buf, static_cast<std::size_t>(n));
  }
  close(pipe_fd[0]);
  int status = 0;
  while (waitpid(child, &status, 0) < 0 && errno == EINTR) {
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) return why.empty() ? "cannot test it: the probe process failed" : why;
  return why;
}

void ParticipantWaiter::sleep_until(Clock::time_point deadline) {
  while (!stop_requested() && Clock::now() < deadline)
    std::this_thread::sleep_until(std::min(deadline, Clock::now() + std::chrono::milliseconds(50)));
}

bool settle_realtime_priority(int priority) {
  sched_param p{};
  p.sched_priority = priority;
  bool all = true;
  std::error_code ec;
  for (const auto& task : std::filesystem::directory_iterator("/proc/self/task", ec)) {
    const std::string tid = task.path().filename().string();
    if (sched_setscheduler(static_cast<pid_t>(std::stol(tid)), SCHED_FIFO, &p) != 0) {
      spdlog::warn("--settled-priority {}: thread {} stays at its priority: {}", priority, tid, std::strerror(errno));
      all = false;
    }
  }
  if (ec) {
    spdlog::warn("--settled-priority {}: cannot list /proc/self/task: {}", priority, ec.message());
    return false;
  }
  if (all) spdlog::info("SCHED_FIFO priority {} from now on (--settled-priority)", priority);
  return all;
}

Scenario load_process_scenario(ProcessOptions& o) {
  std::vector<Override> ov;
  for (const auto& s : o.sets) ov.push_back(parse_override(s));
  if (!wait_while_empty(o.scenario, std::chrono::milliseconds(0))) {
    spdlog::warn("scenario {} is empty; waiting up to 10 s for it to be written (a mounted ConfigMap can be at first)",
                 o.scenario);
    wait_while_empty(o.scenario, std::chrono::seconds(10));
  }
  Scenario s = load_scenario(o.scenario, ov);
  if (o.security == "off")
    o.security_dir.clear();
  else if (!o.security.empty())
    o.security_dir = o.security;
  else if (s.security)
    o.security_dir = (std::filesystem::path(o.run_dir) / "security").string();
  o.run_processes = s.followers_count() + 3;
  return s;
}

double announcement_period_for(int run_processes) {
  return std::clamp((run_processes - 1) / 100.0, 0.1, 1.0);
}

ParticipantOptions participant_options(const ProcessOptions& o, const std::string& name, const std::string& identity) {
  auto p = tool_participant_options(o.domain, name, o.transport, topics::run_partition(o.run_id), o.security_dir, identity);
  p.announcement_period_s = announcement_period_for(o.run_processes);
  p.leave_quietly = true;
  return p;
}

void acknowledge_before_leaving(Participant& participant, const std::string& what) {
  if (participant.wait_acknowledged(kEndOfRunAcknowledgment)) return;
  spdlog::warn("{} not acknowledged by every reader within {} s of the end", what,
               std::chrono::duration<double>(kEndOfRunAcknowledgment).count());
}

int end_process(int code) {
  if (quietly_left_participants() == 0) return code;
  spdlog::shutdown();
  std::fflush(nullptr);
  std::_Exit(code);
}

ParticipantOptions tool_participant_options(int domain, const std::string& name, const std::string& transport,
                                            const std::string& partition, const std::string& security_dir,
                                            const std::string& identity) {
  ParticipantOptions p;
  p.domain = domain;
  p.name = name;
  p.profiles_file = profiles_file_for(transport);
  p.profile = "kairos";
  p.partition = partition;
  p.announcement_period_s = 0.1;  // a tool waits for processes that start after it
  if (!security_dir.empty()) p.security = security::identity_files(security_dir, identity);
  return p;
}

void install_stop_handlers() {
  struct sigaction sa {};
  sa.sa_handler = on_stop_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

const std::atomic<bool>& stop_requested() { return g_stop; }

int process_main(const std::string& description, int argc, char** argv, ProcessOptions& options,
                 const std::function<void(CLI::App&)>& extra_options, const std::function<int()>& body) {
  CLI::App app{description};
  add_process_options(app, options);
  if (extra_options) extra_options(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitUsage;
  }
  install_stop_handlers();
  const std::string name = app.get_name().empty() ? std::string(argv[0]) : app.get_name();
  try {
    if (options.settled_priority > 0 && options.realtime_priority <= 0)
      throw UsageError("--settled-priority " + std::to_string(options.settled_priority) + " needs --realtime-priority");
    apply_realtime_priority(options.realtime_priority);
    return end_process(body());
  } catch (const UsageError& e) {
    spdlog::error("{}", e.what());
    return end_process(kExitUsage);
  } catch (const ScenarioError& e) {
    spdlog::error("bad scenario: {}", e.what());
    return end_process(kExitBadScenario);
  } catch (const security::SecurityError& e) {
    spdlog::error("security: {} -- refusing to start", e.what());
    return end_process(kExitSecurity);
  } catch (const PeerTimeout& e) {
    if (stop_requested()) {  // SIGINT/SIGTERM while waiting for peers (await_peers): a stop, not a failure
      spdlog::info("{}", e.what());
      return end_process(kExitInterrupted);
    }
    spdlog::error("{}", e.what());
    return end_process(kExitPeerTimeout);
  } catch (const TransportError& e) {
    spdlog::error("transport: {}", e.what());
    return end_process(kExitTransport);
  } catch (const std::exception& e) {
    spdlog::error("error: {}", e.what());
    return end_process(kExitFailure);
  }
}

}  // namespace kairos::dds
