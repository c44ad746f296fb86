#include "kairos/dds/messages.hpp"

#include <cmath>

namespace kairos::dds {
namespace {

std::string finite_of_size(const std::vector<double>& v, std::size_t size, const char* what) {
  if (v.size() != size)
    return std::string(what) + " has " + std::to_string(v.size()) + " entries, expected " + std::to_string(size);
  for (std::size_t k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k])) return std::string(what) + "[" + std::to_string(k) + "] is not finite";
  return {};
}

std::string first_error(std::initializer_list<std::string> errors) {
  for (const auto& e : errors)
    if (!e.empty()) return e;
  return {};
}

std::string check_source(int got, int expected) {
  if (got != expected) return "source follower " + std::to_string(got) + ", expected " + std::to_string(expected);
  return {};
}

}  // namespace

std::vector<double> to_std(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
Vec to_vec(const std::vector<double>& v) {
  return Eigen::Map<const Vec>(v.data(), static_cast<Eigen::Index>(v.size()));
}

kairos::msg::StepStamp stamp(unsigned long long run_id, long step, double t) {
  kairos::msg::StepStamp s;
  s.run_id(run_id);
  s.step(step);
  s.t(t);
  return s;
}

std::string check_stamp(const kairos::msg::StepStamp& s, unsigned long long run_id, long step) {
  if (s.run_id() != run_id) return "run id " + std::to_string(s.run_id()) + ", expected " + std::to_string(run_id);
  if (s.step() != step) return "step " + std::to_string(s.step()) + ", expected " + std::to_string(step);
  if (!std::isfinite(s.t())) return "time is not finite";
  return {};
}

std::string check_state(const kairos::msg::State& m, const Scenario& s, unsigned long long run_id, long step, int f) {
  return first_error({check_stamp(m.stamp(), run_id, step), check_source(m.follower(), f),
                      finite_of_size(m.x(), static_cast<std::size_t>(s.n), "x")});
}

std::string check_leader(const kairos::msg::LeaderState& m, const Scenario& s, unsigned long long run_id, long step) {
  return first_error({check_stamp(m.stamp(), run_id, step), finite_of_size(m.x(), static_cast<std::size_t>(s.n), "x0")});
}

std::string check_status(const kairos::msg::Status& m, const Scenario& s, unsigned long long run_id, long step, int f) {
  const auto n = static_cast<std::size_t>(s.n), mm = static_cast<std::size_t>(s.m);
  std::string bound;
  if (m.last_command().size() == mm)
    for (std::size_t l = 0; l < mm; ++l)
      if (!(std::abs(m.last_command()[l]) < s.control.u_bar(static_cast<Eigen::Index>(l))))
        bound = "last_command[" + std::to_string(l) + "] is outside (-u_bar, u_bar)";
  return first_error({check_stamp(m.stamp(), run_id, step), check_source(m.follower(), f),
                      finite_of_size(m.shifted_state(), n, "shifted_state"),
                      finite_of_size(m.input_diagonal(), mm, "input_diagonal"),
                      finite_of_size(m.disturbance_diagonal(), mm, "disturbance_diagonal"),
                      finite_of_size(m.last_command(), mm, "last_command"), bound});
}

std::string check_command(const kairos::msg::Command& m, const Scenario& s, unsigned long long run_id, long step, int f) {
  const auto mm = static_cast<std::size_t>(s.m);
  std::string bound;
  if (m.u().size() == mm)
    for (std::size_t l = 0; l < mm; ++l)
      if (!(std::abs(m.u()[l]) < s.control.u_bar(static_cast<Eigen::Index>(l))))
        bound = "u[" + std::to_string(l) + "] is outside (-u_bar, u_bar)";
  return first_error({check_stamp(m.stamp(), run_id, step), check_source(m.follower(), f),
                      finite_of_size(m.u(), mm, "u"), bound});
}

std::string check_attack(const kairos::msg::Attack& m, const Scenario& s, unsigned long long run_id, long step, int f) {
  return first_error({check_stamp(m.stamp(), run_id, step), check_source(m.follower(), f),
                      finite_of_size(m.u(), static_cast<std::size_t>(s.m), "u")});
}

kairos::msg::Status to_message(const agent::NeighbourStatus& st, unsigned long long run_id, long step, double t) {
  kairos::msg::Status m;
  m.stamp(stamp(run_id, step, t));
  m.follower(static_cast<uint16_t>(st.id));
  m.shifted_state(to_std(st.shifted_state));
  m.input_diagonal(to_std(st.input_diagonal));
  m.disturbance_diagonal(to_std(st.disturbance_diagonal));
  m.last_command(to_std(st.last_command));
  return m;
}

agent::NeighbourStatus from_message(const kairos::msg::Status& m) {
  return {m.follower(), to_vec(m.shifted_state()), to_vec(m.input_diagonal()), to_vec(m.disturbance_diagonal()),
          to_vec(m.last_command())};
}

}  // namespace kairos::dds
