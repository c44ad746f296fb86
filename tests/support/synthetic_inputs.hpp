#pragma once
// A smooth synthetic trajectory for follower 1 and its neighbours: the inputs
// of a FollowerController step without a plant, for the micro benchmarks and
// the allocation tests.
#include <cmath>
#include <vector>

#include "kairos/neighbour_status.hpp"
#include "kairos/scenario.hpp"

namespace kairos::testing {

struct StepInputs {
  SmallVec x;
  std::vector<NeighbourStatus> nbs;
  SmallVec leader;
};

inline StepInputs inputs_at(const Scenario& s, double t) {
  StepInputs in;
  auto wave = [&](int i) {
    SmallVec x = s.followers[static_cast<std::size_t>(i)].x0;
    for (int c = 0; c < s.n; ++c) x(c) += 2.0 * std::sin(0.7 * t + c + i);
    return x;
  };
  in.x = wave(0);
  for (int j : s.graph.neighbours(0)) {
    const SmallVec xj = wave(j);
    in.nbs.push_back({j + 1, xj - s.followers[static_cast<std::size_t>(j)].offset, SmallVec::Ones(s.m),
                      SmallVec::Ones(s.m), SmallVec::Constant(s.m, 0.5 * std::sin(t))});
  }
  in.leader = s.leader.x0 + SmallVec::Constant(s.n, std::cos(0.3 * t));
  return in;
}

/// The learning of paper.yaml, never stopped by the health limits.
inline std::vector<Override> keep_learning() {
  return {parse_override("learning.health.max_weight_norm=1e300"), parse_override("learning.health.max_residual=1e300")};
}

}  // namespace kairos::testing
