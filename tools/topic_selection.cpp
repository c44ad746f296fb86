#include "topic_selection.hpp"

#include <fnmatch.h>

#include "kairos/dds/topics.hpp"

namespace kairos::tools {

namespace topics = kairos::dds::topics;

std::vector<std::string> recorded_topics(int followers, const std::vector<std::string>& patterns) {
  std::vector<std::string> every{topics::clock(), topics::leader_state()};
  for (int i = 1; i <= followers; ++i)
    for (const auto& t : {topics::plant_state(i), topics::agent_status(i), topics::agent_command(i), topics::agent_report(i),
                          topics::attack(i)})
      every.push_back(t);
  std::vector<std::string> out;
  for (const auto& t : every) {
    bool match = patterns.empty();
    for (const auto& p : patterns) match = match || fnmatch(p.c_str(), t.c_str(), 0) == 0;
    if (match) out.push_back(t);
  }
  return out;
}

}  // namespace kairos::tools
