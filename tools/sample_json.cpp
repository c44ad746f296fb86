#include "sample_json.hpp"

#include <cmath>

namespace kairos::tools {

namespace msg = kairos::msg;
using nlohmann::json;

namespace {

json num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
json vec(const std::vector<double>& v) {
  json a = json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}
json head(const msg::StepStamp& s, const std::string& topic) {
  return {{"topic", topic}, {"run_id", s.run_id()}, {"step", s.step()}, {"t", s.t()}};
}

}  // namespace

json to_json(const msg::State& m, const std::string& t) { auto j = head(m.stamp(), t); j["follower"] = m.follower(); j["x"] = vec(m.x()); return j; }
json to_json(const msg::LeaderState& m, const std::string& t) { auto j = head(m.stamp(), t); j["x"] = vec(m.x()); return j; }
json to_json(const msg::Status& m, const std::string& t) {
  auto j = head(m.stamp(), t);
  j["follower"] = m.follower();
  j["shifted_state"] = vec(m.shifted_state());
  j["input_diagonal"] = vec(m.input_diagonal());
  j["disturbance_diagonal"] = vec(m.disturbance_diagonal());
  j["last_command"] = vec(m.last_command());
  return j;
}
json to_json(const msg::Command& m, const std::string& t) {
  auto j = head(m.stamp(), t);
  j["follower"] = m.follower();
  j["u"] = vec(m.u());
  j["saturated"] = m.saturated();
  j["chi"] = vec(m.chi());
  j["weights"] = vec(m.weights());
  j["residual"] = num(m.residual());
  j["sigma_min"] = num(m.sigma_min());
  j["handovers_accepted"] = m.handovers_accepted();
  j["handovers_rejected"] = m.handovers_rejected();
  return j;
}
json to_json(const msg::Attack& m, const std::string& t) { auto j = head(m.stamp(), t); j["follower"] = m.follower(); j["u"] = vec(m.u()); return j; }
json to_json(const msg::Clock& m, const std::string& t) {
  auto j = head(m.stamp(), t);
  j["action"] = m.action() == msg::CLOCK_STOP ? "stop" : "step";
  j["steps"] = m.steps();
  return j;
}
json to_json(const msg::Report& m, const std::string& t) {
  auto j = head(m.stamp(), t);
  j["follower"] = m.follower();
  j["report"] = json::parse(m.json().to_string(), nullptr, false);
  return j;
}

}  // namespace kairos::tools
