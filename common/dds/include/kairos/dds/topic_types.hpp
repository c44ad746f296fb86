#pragma once
// The IDL type of every Kairos topic, by name (topics.hpp), for tools that
// take a topic on the command line (kairos-echo, kairos-intruder).
#include <optional>
#include <regex>
#include <string>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/topics.hpp"

namespace kairos::dds {

/// Calls f.template operator()<T, PubSubType>() with the type of `topic`;
/// nullopt when `topic` is not a Kairos topic.
template <class F>
auto visit_topic_type(const std::string& topic, F&& f)
    -> std::optional<decltype(f.template operator()<kairos::msg::Clock, kairos::msg::ClockPubSubType>())> {
  namespace msg = kairos::msg;
  static const std::regex state(R"(kairos/plant/state/\d+)"), status(R"(kairos/agent/\d+/status)"),
      cmd(R"(kairos/agent/\d+/cmd)"), report(R"(kairos/agent/\d+/report)"), attack(R"(kairos/attack/\d+)");
  if (std::regex_match(topic, state)) return f.template operator()<msg::State, msg::StatePubSubType>();
  if (topic == topics::leader_state()) return f.template operator()<msg::LeaderState, msg::LeaderStatePubSubType>();
  if (std::regex_match(topic, status)) return f.template operator()<msg::Status, msg::StatusPubSubType>();
  if (std::regex_match(topic, cmd)) return f.template operator()<msg::Command, msg::CommandPubSubType>();
  if (std::regex_match(topic, report)) return f.template operator()<msg::Report, msg::ReportPubSubType>();
  if (std::regex_match(topic, attack)) return f.template operator()<msg::Attack, msg::AttackPubSubType>();
  if (topic == topics::clock()) return f.template operator()<msg::Clock, msg::ClockPubSubType>();
  return std::nullopt;
}

}  // namespace kairos::dds
