#include "kairos/dds/topics.hpp"

namespace kairos::dds::topics {

std::string plant_state(int i) { return "kairos/plant/state/" + std::to_string(i); }
std::string leader_state() { return "kairos/leader/state"; }
std::string agent_status(int i) { return "kairos/agent/" + std::to_string(i) + "/status"; }
std::string agent_command(int i) { return "kairos/agent/" + std::to_string(i) + "/cmd"; }
std::string agent_report(int i) { return "kairos/agent/" + std::to_string(i) + "/report"; }
std::string attack(int i) { return "kairos/attack/" + std::to_string(i); }
std::string clock() { return "kairos/clock"; }
std::string run_partition(unsigned long long run_id) { return "kairos." + std::to_string(run_id); }

}  // namespace kairos::dds::topics
