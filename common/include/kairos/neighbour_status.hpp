#pragma once
// The content of a follower's status topic (kairos/agent/<j>/status): what a
// follower's neighbours need from it to form their chi and their running cost.
// A bus-level value: the agent produces it, the attacker forges it, the
// messages layer (kairos/dds/messages.hpp) carries it.
#include "kairos/linalg.hpp"

namespace kairos {

/// What follower j publishes for its neighbours (the status topic), before it
/// needs any neighbour data: x_j - h_j, diag g_j(x_j), diag d_j(x_j), and its
/// command of the previous step.
struct NeighbourStatus {
  int id = 0;  ///< 1-based
  SmallVec shifted_state;
  SmallVec input_diagonal;
  SmallVec disturbance_diagonal;
  SmallVec last_command;
};

}  // namespace kairos
