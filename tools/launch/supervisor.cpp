#include "supervisor.hpp"

#include <fcntl.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <thread>

#include "../netns.hpp"

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace kairos::tools {

std::string Child::describe() const {
  if (running) return "running";
  if (WIFEXITED(status)) return "exit " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status))
    return "killed by signal " + std::to_string(WTERMSIG(status)) + " (" + strsignal(WTERMSIG(status)) + ")";
  return "unknown";
}
bool Child::succeeded() const { return !running && WIFEXITED(status) && WEXITSTATUS(status) == 0; }
bool Child::failed() const { return !running && !succeeded() && !expected_death && !service; }
bool Child::timed_out() const { return !running && WIFEXITED(status) && WEXITSTATUS(status) == 4; }

Supervisor::Supervisor(std::vector<Child> children, std::string log_dir, const NetnsFabric* fabric)
    : children_(std::move(children)), log_dir_(std::move(log_dir)), fabric_(fabric) {
  for (const auto& c : children_)
    if (access(c.argv.at(0).c_str(), X_OK) != 0)
      throw std::runtime_error("cannot find " + c.argv[0] +
                               (c.service ? " (install fastdds-tools)" : " (build every target, or pass --bin-dir)"));
}

Supervisor::~Supervisor() {
  if (any_alive()) stop_all(SIGKILL, std::chrono::milliseconds(0));
}

std::string log_file(const std::string& log_dir, const std::string& name, int restart) {
  const std::string suffix = restart > 0 ? ".restart-" + std::to_string(restart) : "";
  return (fs::path(log_dir) / (name + suffix + ".log")).string();
}

std::string Supervisor::log_path(const Child& c) const { return log_file(log_dir_, c.name, c.restarts); }

void Supervisor::spawn(Child& c, const std::string& log) {
  const pid_t launcher = getpid();
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error(std::string("fork failed: ") + std::strerror(errno));
  if (pid == 0) {
    // The child dies with the launcher: no orphans even if the launcher is SIGKILLed.
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != launcher) _exit(127);
    if (c.host != -2 && (!fabric_ || !fabric_->enter(c.host))) {
      std::fprintf(stderr, "kairos-launch: cannot enter the network namespace of %s\n", c.name.c_str());
      _exit(126);
    }
    signal(SIGINT, SIG_IGN);  // Ctrl-C reaches the launcher, which forwards a clean stop
    signal(SIGHUP, SIG_IGN);  // so does a hang-up
    signal(SIGPIPE, SIG_DFL);  // the launcher ignores it; a process gets the default back
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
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
}

void Supervisor::spawn_all(std::chrono::milliseconds spacing) {
  for (auto& c : children_) {
    spawn(c, log_path(c));
    if (c.service && c.ready_marker.empty())
      std::this_thread::sleep_for(std::chrono::milliseconds(300));  // the server listens before its clients start
    if (!c.ready_marker.empty()) {
      const auto end = Clock::now() + std::chrono::seconds(5);
      while (Clock::now() < end && last_marked(log_path(c), c.ready_marker).empty()) {
        reap();
        if (!c.running) break;  // it failed to start; the run goes on without it
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
    }
    std::this_thread::sleep_for(spacing);
  }
}

void Supervisor::let_services_end(std::chrono::milliseconds grace) {
  auto lingering = [this] {
    for (const auto& c : children_)
      if (c.running && c.ends_after_run) return true;
    return false;
  };
  for (int round = 0; round < 2 && lingering(); ++round) {
    if (round == 1)
      for (auto& c : children_)
        if (c.running && c.ends_after_run) kill(c.pid, SIGTERM);
    const auto end = Clock::now() + (round == 0 ? grace : std::chrono::milliseconds(3000));
    while (lingering() && Clock::now() < end) reap(), std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

void Supervisor::restart(Child& c) {
  // Back into a run under way: an agent from its checkpoint, the leader
  // without waiting for a pinned agent that is down (kairos-leader --joining).
  const char* rejoin = c.name.rfind("kairos-agent-", 0) == 0 ? "--resume" : c.name == "kairos-leader" ? "--joining" : nullptr;
  if (rejoin && std::find(c.argv.begin(), c.argv.end(), std::string(rejoin)) == c.argv.end()) c.argv.push_back(rejoin);
  ++c.restarts;
  c.expected_death = false;
  spawn(c, log_path(c));
}

void Supervisor::reap() {
  int status = 0;
  pid_t pid;
  while ((pid = waitpid(-1, &status, WNOHANG)) > 0)
    for (auto& c : children_)
      if (c.pid == pid) {
        c.running = false;
        c.status = status;
      }
}

void Supervisor::signal_all(int sig) {
  for (auto& c : children_)
    if (c.running) kill(c.pid, sig);
}

void Supervisor::stop_all(int sig, std::chrono::milliseconds grace) {
  signal_all(sig);
  const auto end = Clock::now() + grace;
  while (any_alive() && Clock::now() < end) {
    reap();
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  if (!any_alive()) return;
  signal_all(SIGKILL);
  while (any_alive()) {
    reap();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
}

void Supervisor::kill_now(Child& c) {
  c.expected_death = true;
  kill(c.pid, SIGKILL);
  while (c.running) reap(), std::this_thread::sleep_for(std::chrono::milliseconds(2));
}

void Supervisor::reset_for_attempt(int attempt) {
  stop_all(SIGKILL, std::chrono::milliseconds(0));
  for (auto& c : children_) {
    std::error_code ec;
    fs::rename(log_path(c), fs::path(log_dir_) / (c.name + ".attempt-" + std::to_string(attempt) + ".log"), ec);
    c.running = false;
    c.status = 0;
    c.expected_death = false;
    c.restarts = 0;
  }
}

bool Supervisor::any_running() const {
  for (const auto& c : children_)
    if (c.running && !c.service) return true;
  return false;
}
bool Supervisor::any_alive() const {
  for (const auto& c : children_)
    if (c.running) return true;
  return false;
}
Child* Supervisor::find(const std::string& name) {
  for (auto& c : children_)
    if (c.name == name) return &c;
  return nullptr;
}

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

std::string last_marked(const std::string& path, const std::string& marker) {
  std::ifstream in(path);
  std::string found;
  for (std::string line; std::getline(in, line);)
    if (const auto at = line.find(marker); at != std::string::npos) found = line.substr(at + marker.size());
  return found;
}

}  // namespace kairos::tools
