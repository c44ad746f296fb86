// kairos-launch: starts every process of a scenario on this host, watches
// them, and leaves the same run directory as kairos-sim.
//
// Process faults (scenario faults.events with kind: kill): the launcher
// follows the plant's clock through an observer participant (best effort,
// it never slows the run) and SIGKILLs the named process when the run
// reaches `at`; with restart_after it starts it again when the run reaches
// at + restart_after (an agent with --resume, from its checkpoint). With
// --restart-crashed an agent that dies unexpectedly is restarted the same way.
#include <CLI/CLI.hpp>
#include <fcntl.h>
#include <nlohmann/json.hpp>
#include <sched.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <memory>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/scenario.hpp"
#include "kairos/security/artifacts.hpp"
#include "emit.hpp"
#include "netns.hpp"
#include "kairos/sim/plots.hpp"
#include "kairos/files.hpp"
#include "kairos/summary.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

std::atomic<int> g_signal{0};
extern "C" void on_signal(int s) { g_signal.store(s); }

struct Child {
  std::string name;
  std::vector<std::string> argv;
  pid_t pid = -1;
  bool running = false;
  int status = 0;  // waitpid status
  bool expected_death = false;  // killed by a scheduled fault; not a failure
  bool service = false;         // runs until the launcher stops it (the Discovery Server)
  int host = -2;                // namespace mode: the host namespace (-1: the switch), -2: none
  int restarts = 0;
  std::string describe() const {
    if (running) return "running";
    if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
    if (WIFSIGNALED(status)) return std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
    return "unknown";
  }
  bool succeeded() const { return !running && WIFEXITED(status) && WEXITSTATUS(status) == 0; }
  bool failed() const { return !running && !succeeded() && !expected_death && !service; }
};

std::string self_dir() {
  std::error_code ec;
  const auto p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string(".") : p.parent_path().string();
}

const kairos::tools::NetnsFabric* g_fabric = nullptr;  // namespace mode

pid_t spawn(Child& c, const std::string& log_path) {
  const pid_t launcher = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // The child dies with the launcher: no orphans even if the launcher is SIGKILLed.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != launcher) _exit(127);
    if (c.host != -2 && (!g_fabric || !g_fabric->enter(c.host))) {
      std::fprintf(stderr, "kairos-launch: cannot enter the network namespace of %s\n", c.name.c_str());
      _exit(126);
    }
    signal(SIGINT, SIG_IGN);  // Ctrl-C reaches the launcher, which forwards a clean stop
    const int fd = open(log_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, STDOUT_FILENO);
      dup2(fd, STDERR_FILENO);
      close(fd);
    }
    std::vector<char*> args;
    for (auto& a : c.argv) args.push_back(a.data());
    args.push_back(nullptr);
    execv(args[0], args.data());
    std::fprintf(stderr, "kairos-launch: cannot execute %s: %s\n", args[0], std::strerror(errno));
    _exit(127);
  }
  c.pid = pid;
  c.running = true;
  return pid;
}

void signal_all(std::vector<Child>& children, int sig) {
  for (auto& c : children)
    if (c.running) kill(c.pid, sig);
}

void reap(std::vector<Child>& children) {
  int status = 0;
  pid_t pid;
  while ((pid = waitpid(-1, &status, WNOHANG)) > 0)
    for (auto& c : children)
      if (c.pid == pid) {
        c.running = false;
        c.status = status;
      }
}

bool any_running(const std::vector<Child>& children) {
  for (const auto& c : children)
    if (c.running && !c.service) return true;
  return false;
}
bool any_alive(const std::vector<Child>& children) {
  for (const auto& c : children)
    if (c.running) return true;
  return false;
}

// Waits up to `grace` for every child, then SIGKILLs the rest.
void stop_all(std::vector<Child>& children, int sig, std::chrono::milliseconds grace) {
  signal_all(children, sig);
  const auto end = Clock::now() + grace;
  while (any_alive(children) && Clock::now() < end) {
    reap(children);
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (any_alive(children)) {
    signal_all(children, SIGKILL);
    while (any_alive(children)) {
      reap(children);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  }
}

// The last `lines` lines of a child's log, each prefixed "  | ", so that a
// failure's cause is on the terminal (and in CI's output), not only on disk.
std::string log_tail(const std::string& path, std::size_t lines) {
  std::ifstream in(path);
  std::vector<std::string> last;
  for (std::string line; std::getline(in, line);) {
    last.push_back(std::move(line));
    if (last.size() > lines) last.erase(last.begin());
  }
  std::string out;
  for (const auto& l : last) out += "  | " + l + "\n";
  return out;
}

struct LaunchOptions {
  std::string scenario, out, mode = "lockstep", transport = "default", bin_dir, sweep;
  std::vector<std::string> sets;
  double scale = 1.0;
  int domain = 0;
  unsigned long long run_id = 0;
  double startup_timeout = 30, step_timeout = 10, max_wall = 0;
  bool no_plots = false, quiet = false, restart_crashed = false;
  std::string isolation = "none", discovery = "multicast";
  std::vector<std::string> partitions;  // NAME:FROM:TO
  std::string emit, image = "kairos:latest";
  int max_restarts = 3;
  bool secure = false;            // --secure: DDS-Security on whatever the scenario says
  std::string security_dir;       // --security DIR: existing artifacts (default: made in <run-dir>/security)
  std::string make_security;      // --make-security DIR: make the artifacts and exit
  int valid_days = 30;
  int startup_attempts = 5;       // secure runs: startups that never matched are retried
};

struct RunResult {
  int code = 0;
  nlohmann::json summary;
};

RunResult launch_one(const LaunchOptions& o, const kairos::Scenario& scenario, const std::string& resolved, double scale,
                     const std::string& dir, unsigned long long run_id) {
  fs::create_directories(fs::path(dir) / "logs");
  const std::string scenario_file = (fs::path(dir) / "scenario.resolved.yaml").string();
  kairos::write_atomically(scenario_file, resolved);
  fs::remove(fs::path(dir) / "summary.json");
  fs::remove(fs::path(dir) / "attacker.json");
  fs::remove(fs::path(dir) / "telemetry.csv");
  const std::string bin = o.bin_dir.empty() ? self_dir() : o.bin_dir;
  char scale_text[32];
  std::snprintf(scale_text, sizeof scale_text, "%.17g", scale);
  auto common = [&](std::vector<std::string> argv) {
    for (const std::string& a :
         {std::string("--scenario"), scenario_file, std::string("--run-dir"), dir, std::string("--domain"),
          std::to_string(o.domain), std::string("--run-id"), std::to_string(run_id), std::string("--scale"),
          std::string(scale_text), std::string("--mode"), o.mode, std::string("--transport"), o.transport,
          std::string("--startup-timeout"), std::to_string(o.startup_timeout), std::string("--step-timeout"),
          std::to_string(o.step_timeout)})
      argv.push_back(a);
    return argv;
  };
  // DDS-Security: every process gets --security DIR (made here unless given).
  std::string security_dir;
  if (o.secure || scenario.security || !o.security_dir.empty()) {
    if (o.discovery == "server")
      throw std::invalid_argument(
          "--discovery server with DDS-Security is not supported: fast-discovery-server runs without an identity,\n"
          "so secure clients never authenticate with it (docs/security.md); use multicast discovery");
    security_dir = fs::absolute(o.security_dir.empty() ? (fs::path(dir) / "security") : fs::path(o.security_dir)).string();
    if (o.security_dir.empty()) {
      kairos::security::MakeOptions mo;
      mo.valid_days = o.valid_days;
      const auto made = kairos::security::make_artifacts(scenario, security_dir, mo);
      if (!o.quiet) std::fprintf(stderr, "kairos-launch: DDS-Security on; %zu artifacts made in %s\n", made.size(), security_dir.c_str());
    }
    // Every identity the run needs is checked here first, so that a bad file is
    // reported by the launcher itself (exit 3) rather than by a process's log.
    std::vector<std::string> needed{"plant", "leader", "observer"};
    if (scenario.has_attacker()) needed.push_back("attacker");
    for (int i = 1; i <= scenario.followers_count(); ++i) needed.push_back(kairos::security::agent_identity(i));
    for (const auto& id : needed) kairos::security::check_identity(kairos::security::identity_files(security_dir, id));
  }
  const auto common_args = common;
  auto common_secure = [&](std::vector<std::string> argv) {
    argv = common_args(std::move(argv));
    argv.push_back("--security");
    argv.push_back(security_dir.empty() ? std::string("off") : security_dir);
    return argv;
  };
  std::vector<Child> children;
  children.push_back({"kairos-plant", common_secure({bin + "/kairos-plant"})});
  children.push_back({"kairos-leader", common_secure({bin + "/kairos-leader"})});
  if (scenario.has_attacker()) children.push_back({"kairos-attacker", common_secure({bin + "/kairos-attacker"})});
  for (int i = 1; i <= scenario.followers_count(); ++i)
    children.push_back({"kairos-agent-" + std::to_string(i), common_secure({bin + "/kairos-agent", "--id", std::to_string(i)})});
  // Namespace mode: one namespace per process, a bridge between them.
  std::unique_ptr<kairos::tools::NetnsFabric> fabric;
  if (o.isolation == "netns") {
    char tag[16];
    std::snprintf(tag, sizeof tag, "%06llx", run_id % 0xFFFFFFULL);
    fabric = std::make_unique<kairos::tools::NetnsFabric>(tag, static_cast<int>(children.size()));
    g_fabric = fabric.get();
    for (std::size_t i = 0; i < children.size(); ++i) children[i].host = static_cast<int>(i);
  }
  // Discovery Server: started first, every participant its client (a profile written into the run directory).
  if (o.discovery == "server") {
    const std::string address = fabric ? kairos::tools::NetnsFabric::switch_address() : std::string("127.0.0.1");
    const int port = 20000 + static_cast<int>(run_id % 20000ULL);
    std::ifstream in(kairos::dds::profiles_file_for("discovery-client"));
    std::stringstream xml;
    xml << in.rdbuf();
    std::string text = xml.str();
    auto put = [&text](const std::string& from, const std::string& to) {
      const auto at = text.find(from);
      if (at != std::string::npos) text.replace(at, from.size(), to);
    };
    put("<address>127.0.0.1</address>", "<address>" + address + "</address>");
    put("<port>11811</port>", "<port>" + std::to_string(port) + "</port>");
    const std::string profile = (fs::path(dir) / "dds-discovery-client.xml").string();
    kairos::write_atomically(profile, text);
    for (auto& c : children)
      for (std::size_t a = 0; a + 1 < c.argv.size(); ++a)
        if (c.argv[a] == "--transport") c.argv[a + 1] = profile;
    Child server{"fast-discovery-server", {"/usr/bin/fast-discovery-server", "-i", "0", "-l", address, "-p", std::to_string(port)}};
    server.service = true;
    server.host = fabric ? -1 : -2;
    children.insert(children.begin(), server);
  }
  for (const auto& c : children)
    if (access(c.argv[0].c_str(), X_OK) != 0)
      throw std::runtime_error("cannot find " + c.argv[0] + (c.service ? " (install fastdds-tools)" : " (build every target, or pass --bin-dir)"));

  const auto t0 = Clock::now();
  const double t0_unix = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  // With DDS-Security the processes start 150 ms apart: Fast DDS 2.9 sometimes
  // leaves a pair of participants that authenticate at the same moment
  // without key material for good (docs/security.md); spacing them out made
  // that rarer, and a startup that fails this way is retried below.
  auto spawn_all = [&] {
    for (auto& c : children) {
      spawn(c, (fs::path(dir) / "logs" / (c.name + ".log")).string());
      if (c.service) std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the server listens before its clients start
      if (!security_dir.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(150));
    }
  };
  spawn_all();
  if (!o.quiet)
    std::fprintf(stderr, "kairos-launch: run %llu, %zu processes (%s, %s), logs in %s/logs\n", run_id, children.size(),
                 o.mode.c_str(), o.transport.c_str(), dir.c_str());

  // Process faults and crash restarts follow the run's clock.
  struct Scheduled {
    kairos::ProcessFault fault;
    bool killed = false, restarted = false;
    long kill_step = -1, restart_step = -1;
    double kill_wall = 0;
  };
  std::vector<Scheduled> schedule;
  for (const auto& f : scenario.faults.process) schedule.push_back({f});
  std::unique_ptr<kairos::dds::Participant> observer;
  std::unique_ptr<kairos::dds::Reader<kairos::msg::Clock>> clock;
  // Network partitions (namespace mode): a process's interface down on [from, to) of run time.
  struct Partition {
    std::string name;
    double from, to;
    int host = -1;
    bool down = false, up = false;
  };
  std::vector<Partition> partitions;
  for (const auto& text : o.partitions) {
    const auto a = text.find(':'), b = text.rfind(':');
    Partition p;
    try {
      if (a == std::string::npos || a == b) throw std::invalid_argument("");
      p.name = text.substr(0, a);
      p.from = std::stod(text.substr(a + 1, b - a - 1));
      p.to = std::stod(text.substr(b + 1));
    } catch (const std::exception&) {
      throw std::invalid_argument("--partition '" + text + "': expected NAME:FROM:TO, e.g. kairos-agent-2:5:8");
    }
    if (!(p.to > p.from) || p.from < 0) throw std::invalid_argument("--partition '" + text + "': expected 0 <= FROM < TO (s of run time)");
    for (const auto& c : children)
      if (c.name == p.name) p.host = c.host;
    if (p.host < 0) throw std::invalid_argument("--partition '" + text + "': no process " + p.name + " in namespace mode");
    partitions.push_back(p);
  }
  if (!schedule.empty() || o.restart_crashed || !partitions.empty()) {
    const auto po = kairos::dds::tool_participant_options(
        o.domain, "kairos-launch", o.discovery == "server" ? (fs::path(dir) / "dds-discovery-client.xml").string() : o.transport,
        kairos::dds::topics::run_partition(run_id), security_dir);
    if (fabric) {
      // The observer's sockets must live on the bridge: create it inside the switch namespace.
      const int home = open("/proc/self/ns/net", O_RDONLY | O_CLOEXEC);
      if (home < 0 || !fabric->enter(-1)) throw std::runtime_error("cannot enter the switch namespace for the clock observer");
      try {
        observer = std::make_unique<kairos::dds::Participant>(po);
      } catch (...) {
        setns(home, CLONE_NEWNET);
        close(home);
        throw;
      }
      setns(home, CLONE_NEWNET);
      close(home);
    } else {
      observer = std::make_unique<kairos::dds::Participant>(po);
    }
    clock = observer->reader<kairos::msg::Clock, kairos::msg::ClockPubSubType>(kairos::dds::topics::clock(),
                                                                              kairos::dds::TopicKind::Observe);
  }
  long run_step = -1;
  auto find_child = [&](const std::string& name) -> Child* {
    for (auto& c : children)
      if (c.name == name) return &c;
    return nullptr;
  };
  auto restart = [&](Child& c, const char* why) {
    if (c.name.rfind("kairos-agent-", 0) == 0 &&
        std::find(c.argv.begin(), c.argv.end(), std::string("--resume")) == c.argv.end())
      c.argv.push_back("--resume");
    ++c.restarts;
    c.expected_death = false;
    spawn(c, (fs::path(dir) / "logs" / (c.name + ".restart-" + std::to_string(c.restarts) + ".log")).string());
    if (!o.quiet) std::fprintf(stderr, "kairos-launch: restarted %s (%s) at step %ld, pid %d\n", c.name.c_str(), why, run_step, c.pid);
  };
  nlohmann::json process_events = nlohmann::json::array();
  const double dt = scenario.time.dt;

  int attempt = 1;
  const int attempts = security_dir.empty() ? 1 : o.startup_attempts;
  // Counted from the first start: every startup attempt may use its whole timeout.
  const double wall_limit = o.max_wall > 0 ? o.max_wall
                                           : attempts * o.startup_timeout + 60.0 +
                                                 (o.mode == "realtime" ? 2.0 * scenario.time.horizon : 30.0 * scenario.time.horizon);
  std::string failure;
  bool failure_retryable = false;
  int code = 0;
  bool interrupted = false;
  Child& plant = *std::find_if(children.begin(), children.end(), [](const Child& c) { return c.name == "kairos-plant"; });
  for (;;) {
  while (any_running(children)) {
    reap(children);
    if (clock) {
      kairos::msg::Clock c;
      while (clock->take(c))
        if (c.stamp().run_id() == run_id && c.action() == kairos::msg::CLOCK_STEP) run_step = std::max(run_step, static_cast<long>(c.stamp().step()));
    }
    for (auto& sch : schedule) {
      Child* c = find_child(sch.fault.name());
      if (!c) continue;
      const double t = static_cast<double>(run_step) * dt;
      if (!sch.killed && run_step >= 0 && t >= sch.fault.at - 1e-9 && c->running) {
        c->expected_death = true;
        kill(c->pid, SIGKILL);
        sch.killed = true;
        sch.kill_step = run_step;
        sch.kill_wall = std::chrono::duration<double>(Clock::now() - t0).count();
        if (!o.quiet) std::fprintf(stderr, "kairos-launch: fault: SIGKILL %s (pid %d) at step %ld\n", c->name.c_str(), c->pid, run_step);
        // Keep what the agent had on disk when it died (the restored state is compared with it).
        if (sch.fault.process == kairos::ProcessFault::Process::Agent) {
          while (c->running) reap(children), std::this_thread::sleep_for(std::chrono::milliseconds(2));
          const auto ck = fs::path(dir) / "checkpoints" / ("agent-" + std::to_string(sch.fault.agent) + ".json");
          std::error_code ec;
          fs::copy_file(ck, fs::path(dir) / "checkpoints" / ("agent-" + std::to_string(sch.fault.agent) + ".at-kill.json"),
                        fs::copy_options::overwrite_existing, ec);
        }
      }
      if (sch.killed && !sch.restarted && sch.fault.restart_after && t >= sch.fault.at + *sch.fault.restart_after - 1e-9) {
        reap(children);
        if (!c->running) {
          sch.restarted = true;
          sch.restart_step = run_step;
          restart(*c, "scheduled");
        }
      }
    }
    for (auto& p : partitions) {
      const double t = static_cast<double>(run_step) * dt;
      if (!p.down && run_step >= 0 && t >= p.from - 1e-9) {
        fabric->set_link(p.host, false);
        p.down = true;
        if (!o.quiet) std::fprintf(stderr, "kairos-launch: partition: %s cut off at step %ld\n", p.name.c_str(), run_step);
        process_events.push_back({{"process", p.name}, {"event", "partitioned"}, {"from_s", p.from}, {"to_s", p.to}, {"down_at_step", run_step}});
      }
      if (p.down && !p.up && t >= p.to - 1e-9) {
        fabric->set_link(p.host, true);
        p.up = true;
        if (!o.quiet) std::fprintf(stderr, "kairos-launch: partition: %s reconnected at step %ld\n", p.name.c_str(), run_step);
        for (auto& e : process_events)
          if (e["process"] == p.name && e["event"] == "partitioned") e["up_at_step"] = run_step;
      }
    }
    if (o.restart_crashed)
      for (auto& c : children)
        if (!c.running && c.failed() && c.name.rfind("kairos-agent-", 0) == 0 && WIFSIGNALED(c.status) && c.restarts < o.max_restarts) {
          process_events.push_back({{"process", c.name}, {"event", "crashed"}, {"status", c.describe()}, {"step", run_step}});
          restart(c, "crashed");
          process_events.back()["restarted_at_step"] = run_step;
        }
    if (g_signal.load() && !interrupted) {
      interrupted = true;
      std::fprintf(stderr, "kairos-launch: interrupted; stopping every process cleanly\n");
      stop_all(children, SIGTERM, std::chrono::milliseconds(5000));
      code = 130;
      break;
    }
    // A process other than the plant ending badly, or the plant ending badly: stop the rest.
    for (auto& c : children)
      if (c.failed() && failure.empty()) {
        failure = c.name + " (pid " + std::to_string(c.pid) + ") " + c.describe();
        // Only a peer timeout (exit 4) is worth a new startup; a bad file or scenario fails again.
        failure_retryable = WIFEXITED(c.status) && WEXITSTATUS(c.status) == 4;
        const std::string log = dir + "/logs/" + c.name + ".log";
        const std::string tail = log_tail(log, 6);
        std::fprintf(stderr, "kairos-launch: %s; stopping the run (see %s)%s\n%s", failure.c_str(), log.c_str(),
                     tail.empty() ? ", its log is empty" : "; its last lines:", tail.c_str());
        stop_all(children, SIGTERM, std::chrono::milliseconds(3000));
        code = 1;
      }
    if (!plant.running && plant.succeeded()) {
      // The run is over: the others finish on the stop tick; give them a moment.
      const auto end = Clock::now() + std::chrono::milliseconds(static_cast<long>(o.step_timeout * 1000) + 2000);
      while (any_running(children) && Clock::now() < end) {
        reap(children);
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      for (auto& c : children)
        if (c.running && !c.service) failure = c.name + " did not exit after the run and was killed";
      stop_all(children, SIGKILL, std::chrono::milliseconds(0));
      for (auto& c : children)
        if (c.failed() && failure.empty()) failure = c.name + " " + c.describe();
      if (!failure.empty()) code = 1;
      break;
    }
    if (std::chrono::duration<double>(Clock::now() - t0).count() > wall_limit) {
      failure = "the run exceeded its wall-time limit of " + std::to_string(wall_limit) + " s";
      std::fprintf(stderr, "kairos-launch: %s; stopping every process\n", failure.c_str());
      stop_all(children, SIGTERM, std::chrono::milliseconds(3000));
      code = 1;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  // A secure run whose processes never all matched (no step taken: the plant
  // writes telemetry.csv only once every peer is there) is started again.
  if (code == 1 && failure_retryable && !interrupted && attempt < attempts && !fs::exists(fs::path(dir) / "telemetry.csv")) {
    stop_all(children, SIGKILL, std::chrono::milliseconds(0));
    std::fprintf(stderr, "kairos-launch: startup attempt %d of %d failed (%s); starting every process again\n", attempt,
                 attempts, failure.c_str());
    process_events.push_back({{"process", "all"}, {"event", "startup retried"}, {"attempt", attempt}, {"failure", failure}});
    for (auto& c : children) {
      std::error_code ec;
      const auto log = fs::path(dir) / "logs" / (c.name + ".log");
      fs::rename(log, fs::path(dir) / "logs" / (c.name + ".attempt-" + std::to_string(attempt) + ".log"), ec);
      c.running = false;
      c.status = 0;
      c.expected_death = false;
      c.restarts = 0;
    }
    failure.clear();
    code = 0;
    ++attempt;
    spawn_all();
    continue;
  }
  break;
  }
  stop_all(children, SIGTERM, std::chrono::milliseconds(2000));  // the Discovery Server, and anything left
  observer.reset();
  const double wall = std::chrono::duration<double>(Clock::now() - t0).count();

  RunResult r;
  r.code = code;
  const auto summary_path = fs::path(dir) / "summary.json";
  if (fs::exists(summary_path)) {
    std::ifstream in(summary_path);
    r.summary = nlohmann::json::parse(in, nullptr, false);
  }
  if (r.summary.is_discarded() || r.summary.is_null()) r.summary = nlohmann::json::object();
  if (std::ifstream in(fs::path(dir) / "attacker.json"); in) {  // what the spoofing attacker could and could not do
    const auto a = nlohmann::json::parse(in, nullptr, false);
    if (!a.is_discarded()) r.summary["attacker"] = a;
  }
  r.summary["mode"] = o.mode;
  r.summary["transport"] = o.transport;
  r.summary["isolation"] = o.isolation;
  r.summary["discovery"] = o.discovery;
  r.summary["security"] = security_dir.empty() ? nlohmann::json("off") : nlohmann::json(security_dir);
  r.summary["launch_wall_time_s"] = wall;
  if (r.summary.contains("first_step_unix_s"))
    r.summary["launch_to_first_step_s"] = r.summary["first_step_unix_s"].get<double>() - t0_unix;
  auto procs = nlohmann::json::array();
  for (const auto& c : children)
    procs.push_back({{"name", c.name}, {"pid", c.pid}, {"exit_status", c.describe()}, {"ok", !c.failed()}, {"restarts", c.restarts}});
  r.summary["processes"] = procs;
  for (const auto& sch : schedule) {
    nlohmann::json e{{"process", sch.fault.name()}, {"event", "scheduled kill"}, {"at_s", sch.fault.at}};
    e["killed_at_step"] = sch.killed ? nlohmann::json(sch.kill_step) : nlohmann::json(nullptr);
    e["restart_after_s"] = sch.fault.restart_after ? nlohmann::json(*sch.fault.restart_after) : nlohmann::json(nullptr);
    e["restarted_at_step"] = sch.restarted ? nlohmann::json(sch.restart_step) : nlohmann::json(nullptr);
    process_events.push_back(e);
  }
  if (!process_events.empty()) r.summary["process_faults"] = process_events;
  if (!failure.empty()) {
    r.summary["failure"] = failure;
    r.summary["verdict"] = "FAILED: " + failure;
  }
  if (interrupted) r.summary["verdict"] = "INTERRUPTED by the user";
  kairos::write_atomically(summary_path.string(), r.summary.dump(2) + "\n");
  if (code == 0 && !o.no_plots) {
    const auto p = kairos::sim::draw_plots("run", dir);
    if (!p.ok) std::fprintf(stderr, "kairos-launch: %s\n", p.message.c_str());
  }
  return r;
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
  app.add_option("--scenario", o.scenario, "scenario YAML file")->required();
  app.add_option("--out", o.out, "run directory (with --sweep, one per scale under it); required unless --make-security");
  auto* sc = app.add_option("--scale", o.scale, "initial formation-error scaling S")->check(CLI::NonNegativeNumber);
  app.add_option("--sweep", o.sweep, "comma-separated scales, one distributed run each")->excludes(sc);
  app.add_option("--mode", o.mode, "lockstep (deterministic, equals kairos-sim) or realtime (paced at 1/Ts)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))->capture_default_str();
  app.add_option("--transport", o.transport, "Fast DDS profile: default, udp, discovery-client, or an XML file")
      ->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--run-id", o.run_id, "run id (default: random)");
  app.add_option("--set", o.sets, "override a scenario field, key=value (repeatable)");
  app.add_option("--startup-timeout", o.startup_timeout, "seconds for every peer to appear")->capture_default_str();
  app.add_option("--step-timeout", o.step_timeout, "seconds a process waits for a peer within a step")->capture_default_str();
  app.add_option("--max-wall", o.max_wall, "seconds the whole run may take (default: from the horizon)");
  app.add_option("--bin-dir", o.bin_dir, "where the kairos-* executables are (default: next to kairos-launch)");
  app.add_flag("--no-plots", o.no_plots, "do not draw figures");
  app.add_flag("--restart-crashed", o.restart_crashed,
               "restart an agent killed by a signal (e.g. kill -9) with --resume from its checkpoint, instead of\n"
               "stopping the run");
  app.add_option("--max-restarts", o.max_restarts, "restarts per agent with --restart-crashed")->capture_default_str();
  app.add_option("--isolation", o.isolation,
                 "none (every process on this host's network) or netns (each process in its own network namespace,\n"
                 "joined by a bridge the launcher creates and always removes; UDP only; needs root)")
      ->check(CLI::IsMember({"none", "netns"}))->capture_default_str();
  app.add_option("--discovery", o.discovery,
                 "multicast (SPDP) or server (the launcher starts fast-discovery-server and every process is its client)")
      ->check(CLI::IsMember({"multicast", "server"}))->capture_default_str();
  app.add_option("--partition", o.partitions,
                 "namespace mode: cut a process off the network on [FROM, TO) s of run time (its interface down),\n"
                 "NAME:FROM:TO, e.g. kairos-agent-2:5:8 (repeatable)");
  app.add_option("--emit", o.emit,
                 "do not run: write deployment files to --out, one container per process: compose (compose.yaml,\n"
                 "scenario/, dds/, runs/, security/) or k8s (kairos.yaml: ConfigMap, Secret, Discovery Server, Pods)")
      ->check(CLI::IsMember({"compose", "k8s"}));
  app.add_option("--image", o.image, "container image for --emit (built from deploy/docker/Dockerfile)")->capture_default_str();
  app.add_flag_callback("--cleanup-netns", [] {
    const auto left = kairos::tools::NetnsFabric::leftovers();
    std::printf("removed %d leftover namespace(s)\n", kairos::tools::NetnsFabric::remove(left));
    std::exit(0);
  }, "delete every network namespace named kairos-* (left by a launcher that was SIGKILLed) and exit");
  app.add_flag("--secure", o.secure,
               "DDS-Security on (as if the scenario said security: enabled): every process authenticates with its own\n"
               "certificate, may read and write only what the graph gives its role, and all traffic is encrypted")
      ->group("Security");
  app.add_option("--security", o.security_dir,
                 "artifacts directory to use (from --make-security); default: new ones made in <run-dir>/security")
      ->group("Security");
  app.add_option("--make-security", o.make_security,
                 "do not run: make the CAs, identities, governance and permissions of the scenario in DIR and exit\n"
                 "(an existing CA in DIR is kept, so running it again renews identities and documents)")
      ->group("Security");
  app.add_option("--startup-attempts", o.startup_attempts,
                 "secure runs: start every process again when they did not all match within --startup-timeout\n"
                 "(Fast DDS 2.9 sometimes leaves two secure participants unmatched; docs/security.md)")
      ->check(CLI::Range(1, 10))->capture_default_str()->group("Security");
  app.add_option("--valid-days", o.valid_days, "validity of made certificates and permissions")
      ->check(CLI::Range(1, 3650))->capture_default_str()->group("Security");
  app.add_flag("--quiet,-q", o.quiet, "print only the results");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  if (o.out.empty() && o.make_security.empty()) {
    std::fprintf(stderr, "kairos-launch: --out is required\nRun with --help for more information.\n");
    return 2;
  }
  if (o.isolation == "netns" && o.transport == "shm") {
    std::fprintf(stderr, "kairos-launch: --isolation netns needs UDP: shared memory does not cross network namespaces\n");
    return 2;
  }
  if (!o.partitions.empty() && o.isolation != "netns") {
    std::fprintf(stderr, "kairos-launch: --partition needs --isolation netns\n");
    return 2;
  }
  if (o.isolation == "netns" && geteuid() != 0) {
    std::fprintf(stderr, "kairos-launch: --isolation netns needs root (it creates network namespaces)\n");
    return 2;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  try {
    std::vector<kairos::Override> ov;
    for (const auto& s : o.sets) ov.push_back(kairos::parse_override(s));
    // --secure / --security: the run's resolved scenario says so too, so that kairos-sim
    // on scenario.resolved.yaml reproduces it (spoofing refused).
    if (o.secure || !o.security_dir.empty()) ov.push_back(kairos::parse_override("security=enabled"));
    const auto scenario = kairos::load_scenario(o.scenario, ov);
    // A secure startup that fails does so for good (docs/security.md): give up on an attempt sooner.
    if (app.count("--startup-timeout") == 0 && (o.secure || scenario.security || !o.security_dir.empty())) o.startup_timeout = 15;
    const std::string resolved = kairos::resolved_scenario_yaml(o.scenario, ov);
    if (!o.make_security.empty()) {
      kairos::security::MakeOptions mo;
      mo.valid_days = o.valid_days;
      const auto made = kairos::security::make_artifacts(scenario, o.make_security, mo);
      for (const auto& f : made) std::printf("wrote %s\n", f.c_str());
      std::printf("security artifacts for %d followers in %s (CA keys in %s/ca: keep them off the hosts)\n",
                  scenario.followers_count(), o.make_security.c_str(), o.make_security.c_str());
      return 0;
    }
    if (!o.emit.empty()) {
      kairos::tools::EmitOptions eo;
      eo.kind = o.emit;
      eo.image = o.image;
      eo.discovery = o.discovery;
      eo.run_id = o.run_id ? o.run_id : 1;
      eo.domain = o.domain;
      eo.mode = o.mode;
      eo.scale = o.scale;
      eo.secure = o.secure || scenario.security || !o.security_dir.empty();
      eo.valid_days = o.valid_days;
      for (const auto& f : kairos::tools::emit_deployment(scenario, resolved, eo, o.out)) std::printf("wrote %s\n", f.c_str());
      return 0;
    }
    const std::vector<double> scales = o.sweep.empty() ? std::vector<double>{o.scale} : kairos::parse_scales(o.sweep);
    std::mt19937_64 rng(std::random_device{}());
    int worst = 0;
    std::vector<nlohmann::json> results;
    for (double s : scales) {
      const std::string dir = o.sweep.empty() ? o.out : (fs::path(o.out) / kairos::scale_dir_name(s)).string();
      unsigned long long id = o.run_id ? o.run_id : (rng() >> 1) | 1ULL;
      if (o.run_id && !o.sweep.empty()) id = o.run_id + results.size();
      auto r = launch_one(o, scenario, resolved, s, dir, id);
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
