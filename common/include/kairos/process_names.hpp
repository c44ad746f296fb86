#pragma once
// The names of a run's processes: their DDS participant names (which
// DiscoveryObserver::name_of reports and the start-up barriers await), the
// names faults.events and --partition use, and the launcher's log names.
#include <string>

namespace kairos::process_names {

inline constexpr const char* kPlant = "kairos-plant";
inline constexpr const char* kLeader = "kairos-leader";
inline constexpr const char* kAttacker = "kairos-attacker";
/// "kairos-agent-<id>", follower id 1..N.
inline std::string agent(int id) { return "kairos-agent-" + std::to_string(id); }

}  // namespace kairos::process_names
