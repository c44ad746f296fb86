#pragma once
// One follower's part of summary.json (`agents[]`, fields in docs/outputs.md):
// built from its controller by kairos-sim, and published by the kairos-agent
// process as its end-of-run report, which the plant puts into the summary.
#include <nlohmann/json.hpp>

#include "kairos/agent/follower.hpp"
#include "kairos/scenario.hpp"

namespace kairos::agent {

nlohmann::json agent_report(const Scenario& scenario, const FollowerController& controller);

}  // namespace kairos::agent
