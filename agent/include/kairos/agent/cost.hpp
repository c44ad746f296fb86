#pragma once
// The running cost of the local graphical game: defined below the agent
// (kairos/cost.hpp), since every run accounts it too.
#include "kairos/cost.hpp"

namespace kairos::agent {
using kairos::saturated_utility;
using kairos::saturated_utility_gradient;
using kairos::state_penalty;
using kairos::StatePenalty;
}  // namespace kairos::agent
