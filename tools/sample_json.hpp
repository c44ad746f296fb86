#pragma once
// Every Kairos message as one JSON object (kairos-echo's lines, live or from
// a recording): the stamp (topic, run_id, step, t) and the message's fields,
// non-finite numbers as null.
#include <nlohmann/json.hpp>

#include <string>

#include "kairos.h"

namespace kairos::tools {

nlohmann::json to_json(const kairos::msg::State& m, const std::string& topic);
nlohmann::json to_json(const kairos::msg::LeaderState& m, const std::string& topic);
nlohmann::json to_json(const kairos::msg::Status& m, const std::string& topic);
nlohmann::json to_json(const kairos::msg::Command& m, const std::string& topic);
nlohmann::json to_json(const kairos::msg::Attack& m, const std::string& topic);
nlohmann::json to_json(const kairos::msg::Clock& m, const std::string& topic);
nlohmann::json to_json(const kairos::msg::Report& m, const std::string& topic);

}  // namespace kairos::tools
