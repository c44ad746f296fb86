#pragma once
// Bus messages <-> the core's types, the checks every received message passes
// before it is used, and the corruptions a fault experiment applies.
//
// A check returns an empty string when the message is good, else
// "REASON: detail", where REASON is a fixed phrase without numbers (the
// counters in summary.json group by it) and detail says what was wrong.
// Checked: the run id, the stamp (step >= 0, t finite and equal to step * Ts),
// the source follower, every size against the scenario's dimensions, every
// number finite, states within bus.state_bound, commands inside
// (-u_bar, u_bar), input gains > 0. Whether the step is the expected one
// (not from the future, newer than the last accepted) is the link's job
// (link.hpp). No transport in here: kairos-sim uses the same checks.
#include <string>
#include <vector>

#include "kairos.h"
#include "kairos/faults.hpp"
#include "kairos/linalg.hpp"
#include "kairos/neighbour_status.hpp"
#include "kairos/scenario.hpp"
#include "kairos/telemetry.hpp"

namespace kairos::dds {

std::vector<double> to_std(const Vec& v);
Vec to_vec(const std::vector<double>& v);
/// v into `out`, reusing out's storage (no allocation once it has the room).
template <class V>
void assign_std(std::vector<double>& out, const V& v) {
  out.assign(v.data(), v.data() + v.size());
}
/// A message vector of one agent's dimensions; throws std::invalid_argument
/// beyond kMaxStateDim entries (a checked message never has them).
SmallVec to_small(const std::vector<double>& v);

kairos::msg::StepStamp stamp(unsigned long long run_id, long step, double t);

/// The reason part of a check's message (before ": ").
std::string reason_key(const std::string& why);

std::string check_stamp(const kairos::msg::StepStamp& s, const Scenario& scenario, unsigned long long run_id);
std::string check_state(const kairos::msg::State& m, const Scenario& s, unsigned long long run_id, int follower);
std::string check_leader(const kairos::msg::LeaderState& m, const Scenario& s, unsigned long long run_id);
std::string check_status(const kairos::msg::Status& m, const Scenario& s, unsigned long long run_id, int follower);
std::string check_command(const kairos::msg::Command& m, const Scenario& s, unsigned long long run_id, int follower);
std::string check_attack(const kairos::msg::Attack& m, const Scenario& s, unsigned long long run_id, int follower);

/// Fault experiments: what a corrupt fault does to a sample in place (the
/// primary vector's first entry, or the stamp, or the source id).
void corrupt(kairos::msg::State& m, BusFault::Corruption c, const Scenario& s);
void corrupt(kairos::msg::LeaderState& m, BusFault::Corruption c, const Scenario& s);
void corrupt(kairos::msg::Status& m, BusFault::Corruption c, const Scenario& s);
void corrupt(kairos::msg::Command& m, BusFault::Corruption c, const Scenario& s);
void corrupt(kairos::msg::Attack& m, BusFault::Corruption c, const Scenario& s);

kairos::msg::Status to_message(const NeighbourStatus& status, unsigned long long run_id, long step, double t);
/// The same into `out`, reusing its vectors.
void to_message(const NeighbourStatus& status, unsigned long long run_id, long step, double t, kairos::msg::Status& out);
NeighbourStatus from_message(const kairos::msg::Status& m);
/// A telemetry row's agent part from what the plant accepted: `cmd` the last
/// accepted command (its chi, weights, ...; NaN where it carries none, e.g. a
/// forged one), `applied` the command applied, `attack` the accepted attack
/// (none: zero).
void fill_from_command(FollowerRecord& f, const kairos::msg::Command* cmd, const SmallVec& applied,
                       const kairos::msg::Attack* attack, const Scenario& s);

kairos::msg::Command command_message(const Vec& u, int follower, unsigned long long run_id, long step, double t);
/// The same into `out`, reusing its vectors.
void command_message(const SmallVec& u, int follower, unsigned long long run_id, long step, double t,
                     kairos::msg::Command& out);

}  // namespace kairos::dds
