#include "netns.hpp"

#include <fcntl.h>
#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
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

constexpr const char* kNeighbourSysctl = "/proc/sys/net/ipv4/neigh/default/";

long read_sysctl(const std::string& name) {
  std::ifstream f(kNeighbourSysctl + name);
  long v = -1;
  if (!(f >> v) || v < 0) throw std::runtime_error("namespace mode: cannot read " + std::string(kNeighbourSysctl) + name);
  return v;
}

void write_sysctl(const std::string& name, long value, long before, int hosts) {
  std::ofstream f(kNeighbourSysctl + name);
  f << value << '\n';
  f.flush();
  if (!f)
    throw std::runtime_error(std::to_string(hosts) + " namespaces or containers need net.ipv4.neigh.default." + name +
                             " >= " + std::to_string(value) + " (the kernel's IPv4 neighbour table is shared by every "
                             "namespace), but it is " + std::to_string(before) + " and writing it failed (" +
                             std::strerror(errno) + "); raise it by hand: sysctl -w net.ipv4.neigh.default." + name + "=" +
                             std::to_string(value));
}

// Entries in the table now: the first column of /proc/net/stat/arp_cache
// (hex, the same on every CPU's line); 0 if it cannot be read.
long neighbour_entries_now() {
  std::ifstream f("/proc/net/stat/arp_cache");
  std::string header, first;
  if (!std::getline(f, header) || !(f >> first)) return 0;
  try {
    return std::stol(first, nullptr, 16);
  } catch (const std::exception&) {
    return 0;
  }
}

long power_of_two_at_least(long n) {
  long p = 1;
  while (p < n) p *= 2;
  return p;
}

}  // namespace

bool make_room_in_neighbour_table(int hosts) {
  const NeighbourLimits current{read_sysctl("gc_thresh2"), read_sysctl("gc_thresh3")};
  const long entries = neighbour_entries_now();
  const auto raised = raised_neighbour_limits(hosts, entries, current);
  if (!raised) return false;
  if (raised->gc_thresh3 != current.gc_thresh3) write_sysctl("gc_thresh3", raised->gc_thresh3, current.gc_thresh3, hosts);
  if (raised->gc_thresh2 != current.gc_thresh2) write_sysctl("gc_thresh2", raised->gc_thresh2, current.gc_thresh2, hosts);
  std::fprintf(stderr,
               "kairos-launch: raised the kernel's IPv4 neighbour table limits for %d namespaces or containers (about %ld entries "
               "beside %ld in use): net.ipv4.neigh.default.gc_thresh3 %ld -> %ld, gc_thresh2 %ld -> %ld. The table is "
               "shared by every namespace on this host; when it is full, pairs of processes never reach each other "
               "(docs/deploy.md). Left raised after the run.\n",
               hosts, neighbour_entries_needed(hosts), entries, current.gc_thresh3, raised->gc_thresh3, current.gc_thresh2,
               raised->gc_thresh2);
  return true;
}

long neighbour_entries_needed(int hosts) {
  const long h = hosts;
  return h * (h + 3) + h;
}

std::optional<NeighbourLimits> raised_neighbour_limits(int hosts, long entries, const NeighbourLimits& current) {
  const long room = 2 * (entries + neighbour_entries_needed(hosts));
  if (current.gc_thresh3 >= room) return std::nullopt;
  NeighbourLimits out;
  out.gc_thresh3 = power_of_two_at_least(room);
  out.gc_thresh2 = std::max(current.gc_thresh2, out.gc_thresh3 / 2);
  return out;
}

NetnsFabric::NetnsFabric(const std::string& tag, int hosts) : tag_(tag), hosts_(hosts), switch_("kairos-" + tag + "-sw") {
  if (hosts < 1 || hosts > 250) throw std::runtime_error("namespace mode: 1..250 processes, got " + std::to_string(hosts));
  make_room_in_neighbour_table(hosts);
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
