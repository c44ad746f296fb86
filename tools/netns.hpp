#pragma once
// Namespace mode for kairos-launch (--isolation netns): every process of a
// run in its own network namespace, a "host" of its own, all joined to one
// bridge that lives in a switch namespace of the run. Nothing of it is in
// the root namespace, so addresses (10.77.0.0/24) are private to the run and
// two runs never collide; destroying the fabric (also on error, Ctrl-C or an
// exception) deletes every namespace, and with them every veth and the bridge.
//
//   kairos-<tag>-sw     the switch: bridge br0 (multicast snooping off,
//                       10.77.0.254), one veth end per process
//   kairos-<tag>-<i>    process i: eth0 = 10.77.0.<i+1>/24, lo up, default
//                       route and multicast via eth0
//
// Needs root (CAP_NET_ADMIN, CAP_SYS_ADMIN) and iproute2.
//
// The kernel keeps ONE IPv4 neighbour (ARP) table for every network
// namespace on the host, limited by net.ipv4.neigh.default.gc_thresh3
// (1024 by default). Each host of the fabric holds an entry per peer it
// talks to and per multicast group it sends to, so 35 namespaces need about
// 1400: past the limit the kernel refuses new entries ("arp_cache: neighbor
// table overflow!"), the packets to that neighbour are dropped, and whole
// pairs of participants never discover each other (measured with 32
// followers, docs/deploy.md). The fabric raises the limit when it must,
// and says so on stderr; it never lowers it.
#include <optional>
#include <string>
#include <vector>

namespace kairos::tools {

/// The kernel's IPv4 neighbour-table limits (net.ipv4.neigh.default.*).
struct NeighbourLimits {
  long gc_thresh2 = 0;  ///< above it, unused entries are collected within 5 s
  long gc_thresh3 = 0;  ///< the hard limit: no entry beyond it
  bool operator==(const NeighbourLimits&) const = default;
};

/// Entries a fabric of `hosts` namespaces can hold at once: per host its
/// hosts - 1 peers, the switch, the SPDP and IGMP multicast groups and a
/// spare; the switch one per host (the Discovery Server's clients).
long neighbour_entries_needed(int hosts);

/// Pure: the limits to set for a fabric of `hosts` namespaces when the
/// table holds `entries` already, or nullopt if `current` leaves room for
/// twice what is needed (two runs at once). Raised limits are powers of two;
/// neither limit is ever lowered.
std::optional<NeighbourLimits> raised_neighbour_limits(int hosts, long entries, const NeighbourLimits& current);

/// Raises the kernel's neighbour-table limits if they are too small for
/// `hosts` namespaces or containers on this host beside the entries in use
/// (raised_neighbour_limits), and says so on stderr. Returns whether it
/// raised them; throws std::runtime_error with the sysctl to set by hand
/// when writing fails (not root).
bool make_room_in_neighbour_table(int hosts);

class NetnsFabric {
 public:
  /// Creates the switch and `hosts` namespaces, first raising the kernel's
  /// neighbour-table limits if they are too small for them; throws
  /// std::runtime_error naming the command or setting that failed (after
  /// removing what it created).
  NetnsFabric(const std::string& tag, int hosts);
  ~NetnsFabric();
  NetnsFabric(const NetnsFabric&) = delete;
  NetnsFabric& operator=(const NetnsFabric&) = delete;

  int hosts() const { return hosts_; }
  const std::string& host_namespace(int i) const { return names_.at(static_cast<std::size_t>(i)); }
  const std::string& switch_namespace() const { return switch_; }
  std::string host_address(int i) const { return "10.77.0." + std::to_string(i + 1); }
  static std::string switch_address() { return "10.77.0.254"; }

  /// In a forked child before exec: moves the calling process into host i's
  /// namespace (or the switch's with i = -1). Returns false on failure.
  bool enter(int i) const;

  /// A network partition of host i: its interface down (false) or up again.
  void set_link(int i, bool up) const;

  /// Every namespace named kairos-* (leftovers of a launcher that was SIGKILLed).
  static std::vector<std::string> leftovers();
  /// Deletes the given namespaces; returns how many were deleted.
  static int remove(const std::vector<std::string>& names);

 private:
  void destroy();
  std::string tag_;
  int hosts_;
  std::string switch_;
  std::vector<std::string> names_;
  std::vector<std::string> created_;
};

}  // namespace kairos::tools
