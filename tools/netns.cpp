#include "netns.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <stdexcept>

namespace kairos::tools {
namespace {

// Runs `ip ARGS...` (no shell); throws with the command line on failure.
void ip(const std::vector<std::string>& args) {
  std::vector<std::string> argv{"ip"};
  argv.insert(argv.end(), args.begin(), args.end());
  std::string line;
  for (const auto& a : argv) line += (line.empty() ? "" : " ") + a;
  const pid_t pid = fork();
  if (pid < 0) throw std::runtime_error("fork failed for: " + line);
  if (pid == 0) {
    std::vector<char*> c;
    for (auto& a : argv) c.push_back(const_cast<char*>(a.c_str()));
    c.push_back(nullptr);
    const int null = open("/dev/null", O_WRONLY);
    if (null >= 0) dup2(null, STDOUT_FILENO);
    execvp("ip", c.data());
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw std::runtime_error("namespace mode: '" + line + "' failed (exit " +
                             std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                             "; namespace mode needs root and iproute2)");
}

}  // namespace

NetnsFabric::NetnsFabric(const std::string& tag, int hosts) : tag_(tag), hosts_(hosts), switch_("kairos-" + tag + "-sw") {
  if (hosts < 1 || hosts > 250) throw std::runtime_error("namespace mode: 1..250 processes, got " + std::to_string(hosts));
  try {
    ip({"netns", "add", switch_});
    created_.push_back(switch_);
    ip({"-n", switch_, "link", "set", "lo", "up"});
    ip({"-n", switch_, "link", "add", "br0", "type", "bridge", "mcast_snooping", "0"});
    ip({"-n", switch_, "addr", "add", switch_address() + "/24", "dev", "br0"});
    ip({"-n", switch_, "link", "set", "br0", "up"});
    for (int i = 0; i < hosts; ++i) {
      const std::string ns = "kairos-" + tag + "-" + std::to_string(i);
      ip({"netns", "add", ns});
      created_.push_back(ns);
      names_.push_back(ns);
      std::string port = "p";  // (not "p" + ...: GCC 12 warns falsely, -Wrestrict)
      port += std::to_string(i);
      ip({"-n", ns, "link", "add", "eth0", "type", "veth", "peer", "name", port, "netns", switch_});
      ip({"-n", switch_, "link", "set", port, "master", "br0"});
      ip({"-n", switch_, "link", "set", port, "up"});
      ip({"-n", ns, "link", "set", "lo", "up"});
      ip({"-n", ns, "addr", "add", host_address(i) + "/24", "dev", "eth0"});
      ip({"-n", ns, "link", "set", "eth0", "up"});
      ip({"-n", ns, "route", "add", "default", "dev", "eth0"});
    }
  } catch (...) {
    destroy();
    throw;
  }
}

NetnsFabric::~NetnsFabric() { destroy(); }

void NetnsFabric::destroy() {
  remove(created_);
  created_.clear();
}

bool NetnsFabric::enter(int i) const {
  const std::string ns = i < 0 ? switch_ : names_.at(static_cast<std::size_t>(i));
  const int fd = open(("/run/netns/" + ns).c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = setns(fd, CLONE_NEWNET) == 0;
  close(fd);
  return ok;
}

void NetnsFabric::set_link(int i, bool up) const {
  ip({"-n", names_.at(static_cast<std::size_t>(i)), "link", "set", "eth0", up ? "up" : "down"});
  if (up) ip({"-n", names_.at(static_cast<std::size_t>(i)), "route", "replace", "default", "dev", "eth0"});
}

std::vector<std::string> NetnsFabric::leftovers() {
  std::vector<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/run/netns", ec)) {
    const auto name = e.path().filename().string();
    if (name.rfind("kairos-", 0) == 0) out.push_back(name);
  }
  return out;
}

int NetnsFabric::remove(const std::vector<std::string>& names) {
  int n = 0;
  for (auto it = names.rbegin(); it != names.rend(); ++it) {
    try {
      ip({"netns", "delete", *it});
      ++n;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "kairos-launch: could not delete namespace %s: %s\n", it->c_str(), e.what());
    }
  }
  return n;
}

}  // namespace kairos::tools
