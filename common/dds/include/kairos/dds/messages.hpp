#pragma once
// Bus messages <-> the core's types, and the checks every received message
// passes before it is used: right run, right source, expected step, sizes
// within the scenario's dimensions, every number finite. A check returns an
// empty string when the message is good, else what was wrong.
#include <string>
#include <vector>

#include "kairos.h"
#include "kairos/agent/follower.hpp"
#include "kairos/linalg.hpp"
#include "kairos/scenario.hpp"

namespace kairos::dds {

std::vector<double> to_std(const Vec& v);
Vec to_vec(const std::vector<double>& v);

kairos::msg::StepStamp stamp(unsigned long long run_id, long step, double t);

/// Checks common to every message: run id, step, source id.
std::string check_stamp(const kairos::msg::StepStamp& s, unsigned long long run_id, long step);

std::string check_state(const kairos::msg::State& m, const Scenario& s, unsigned long long run_id, long step, int follower);
std::string check_leader(const kairos::msg::LeaderState& m, const Scenario& s, unsigned long long run_id, long step);
std::string check_status(const kairos::msg::Status& m, const Scenario& s, unsigned long long run_id, long step, int follower);
std::string check_command(const kairos::msg::Command& m, const Scenario& s, unsigned long long run_id, long step, int follower);
std::string check_attack(const kairos::msg::Attack& m, const Scenario& s, unsigned long long run_id, long step, int follower);

kairos::msg::Status to_message(const agent::NeighbourStatus& status, unsigned long long run_id, long step, double t);
agent::NeighbourStatus from_message(const kairos::msg::Status& m);

}  // namespace kairos::dds
