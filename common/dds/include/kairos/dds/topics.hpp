#pragma once
// Topic names (DESIGN.md §2). Per-agent topics make the graph visible on the
// bus: agent i subscribes to exactly its own state, its neighbours' status
// and (if pinned) the leader.
#include <string>

namespace kairos::dds::topics {

std::string plant_state(int follower);   ///< kairos/plant/state/<i>
std::string leader_state();              ///< kairos/leader/state
std::string agent_status(int follower);  ///< kairos/agent/<i>/status
std::string agent_command(int follower); ///< kairos/agent/<i>/cmd
std::string agent_report(int follower);  ///< kairos/agent/<i>/report
std::string attack(int follower);        ///< kairos/attack/<i>
std::string clock();                     ///< kairos/clock

/// The DDS partition of a run: every entity of run `run_id` lives in it.
std::string run_partition(unsigned long long run_id);

}  // namespace kairos::dds::topics
