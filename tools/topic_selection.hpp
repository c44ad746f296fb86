#pragma once
// Which of a run's topics a recorder takes: shared by kairos-record and
// kairos-launch --record (which checks --record-topics before anything starts).
#include <string>
#include <vector>

namespace kairos::tools {

/// The topics of a run with `followers` followers that match one of the
/// shell `patterns` (every topic when there are none): the clock, the leader,
/// and per follower its state, status, command, report and attack topics.
std::vector<std::string> recorded_topics(int followers, const std::vector<std::string>& patterns);

}  // namespace kairos::tools
