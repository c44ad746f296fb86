#include "kairos/plant/plant.hpp"

#include <cmath>

#include "kairos/input_model.hpp"
#include "kairos/rk4.hpp"
#include "kairos/trig.hpp"

namespace kairos::plant {

SmallVec drift(const DriftSpec& d, int index, double t, const SmallVec& x) {
  const auto m = x.size() / 2;
  SmallVec f(x.size());
  f.head(m) = x.tail(m);  // p' = v
  if (d.model == DriftSpec::Model::DampedDoubleIntegrator) {
    f.tail(m) = -d.damping.cwiseProduct(x.tail(m));
    return f;
  }
  // paper_planar (Section VI)
  const double theta = d.phase_step * index;
  SmallVec forcing(2);
  forcing << d.forcing_amplitude * trig::cos(d.forcing_frequency(0) * t + theta),
      d.forcing_amplitude * trig::sin(d.forcing_frequency(1) * t + theta);
  return drift(d, x, forcing);
}

SmallVec drift(const DriftSpec& d, const SmallVec& x, const SmallVec& forcing) {
  SmallVec f(x.size());
  f.head(2) = x.tail(2);  // p' = v
  const double px = x(0), py = x(1), vx = x(2), vy = x(3);
  const double c = d.coupling_gain * vx * vy / (1.0 + d.coupling_softening * (vx * vx + vy * vy));
  f(2) = -d.damping(0) * vx + d.sin_gain(0) * trig::sin(d.sin_freq(0) * px) + d.cross_gain * trig::sin(py * vx / d.cross_scale) +
         forcing(0) + c;
  f(3) = -d.damping(1) * vy + d.sin_gain(1) * trig::sin(d.sin_freq(1) * py) + d.cross_gain * trig::sin(px * vy / d.cross_scale) +
         forcing(1) - c;
  return f;
}

DecayingSinusoids forcing_signal(const DriftSpec& d, int index) {
  const double theta = d.phase_step * index;
  DecayingSinusoids s;
  s.channels = {{{SinusoidTerm::Kind::Cos, d.forcing_amplitude, d.forcing_frequency(0), theta}},
                {{SinusoidTerm::Kind::Sin, d.forcing_amplitude, d.forcing_frequency(1), theta}}};
  return s;
}

Vec silent_agent_command(const BusSpec& bus, int m, const Vec* last, long last_step, long k, double dt) {
  if (bus.silent_agent == BusSpec::SilentAgent::HoldLast && last &&
      static_cast<double>(k - last_step) * dt <= bus.hold_limit + 1e-12)
    return *last;
  return Vec::Zero(m);
}

void SilenceLog::note(int index, long k, bool silent, bool liveliness_lost) {
  auto& a = agents_[static_cast<std::size_t>(index)];
  if (!silent) {
    a.open = false;
    // A loss noticed after the agent came back (its restart beat the 2 s
    // lease) belongs to the outage just before.
    if (liveliness_lost && !a.spans.empty()) a.spans.back().liveliness_lost = true;
    return;
  }
  ++a.steps;
  if (!a.open) a.spans.push_back({k, k, false}), a.open = true;
  a.spans.back().to = k;
  if (liveliness_lost) a.spans.back().liveliness_lost = true;
}

nlohmann::json SilenceLog::report(double dt, const BusSpec& bus) const {
  nlohmann::json out = nlohmann::json::array();
  for (std::size_t i = 0; i < agents_.size(); ++i) {
    const auto& a = agents_[i];
    if (a.steps == 0) continue;
    nlohmann::json spans = nlohmann::json::array();
    for (const auto& x : a.spans)
      spans.push_back({{"from_s", static_cast<double>(x.from) * dt}, {"to_s", static_cast<double>(x.to) * dt},
                       {"steps", x.to - x.from + 1}, {"liveliness_lost", x.liveliness_lost}});
    out.push_back({{"agent", i + 1}, {"silent_steps", a.steps}, {"spans", spans},
                   {"fallback", bus.silent_agent == BusSpec::SilentAgent::Zero ? "zero" : "hold_last"}});
  }
  return out;
}

Plant::Plant(const Scenario& scenario, double scale) : scenario_(scenario) {
  for (int i = 0; i < scenario.followers_count(); ++i) {
    states_.push_back(scenario.scaled_initial_state(i, scale));
    const auto& f = scenario.followers[static_cast<std::size_t>(i)];
    auto& w = disturbance_over_step_.emplace_back();
    if (f.disturbance) w.emplace(*f.disturbance, scenario.time.dt);
    auto& forcing = forcing_over_step_.emplace_back();
    if (scenario.drift.model == DriftSpec::Model::PaperPlanar) forcing.emplace(forcing_signal(scenario.drift, i), scenario.time.dt);
  }
  disturbance_now_.resize(states_.size());
  forcing_now_.resize(states_.size());
  evaluate_time_terms();
}

void Plant::evaluate_time_terms() {
  for (std::size_t i = 0; i < states_.size(); ++i) {
    auto& w = disturbance_now_[i];
    if (disturbance_over_step_[i])
      disturbance_over_step_[i]->evaluate(t_, w[0], w[1], w[2]);
    else
      for (auto& v : w) v.setZero(scenario_.m);
    auto& forcing = forcing_now_[i];
    if (forcing_over_step_[i]) forcing_over_step_[i]->evaluate(t_, forcing[0], forcing[1], forcing[2]);
  }
}

SmallVec Plant::disturbance(int i, double t) const {
  // evaluate_time_terms gives omega_i(t_) as value(t_) does, bit for bit.
  if (t == t_) return disturbance_now_[static_cast<std::size_t>(i)][0];
  const auto& f = scenario_.followers[static_cast<std::size_t>(i)];
  if (!f.disturbance) return SmallVec::Zero(scenario_.m);
  return f.disturbance->value(t);
}

void Plant::step(const std::vector<Vec>& applied) {
  const double dt = scenario_.time.dt;
  for (int i = 0; i < followers(); ++i) {
    const SmallVec u = applied[static_cast<std::size_t>(i)];
    const auto m = u.size();
    // The time-only terms (omega_i and the drift's forcing) at RK4's three
    // times t, t + dt/2 (both midpoint stages) and t + dt, for the step at once.
    const auto& w = disturbance_now_[static_cast<std::size_t>(i)];
    const auto& forcing = forcing_now_[static_cast<std::size_t>(i)];
    const bool forced = forcing_over_step_[static_cast<std::size_t>(i)].has_value();
    const double t_half = t_ + 0.5 * dt;  // rk4_step's own expression
    auto rhs = [&](double t, const SmallVec& x) -> SmallVec {
      const int at = t == t_ ? 0 : t == t_half ? 1 : 2;
      SmallVec dx = forced ? drift(scenario_.drift, x, forcing[at]) : drift(scenario_.drift, i, t, x);
      const SmallVec g = input_diagonal(scenario_.input_matrix, i, x);
      const SmallVec d = input_diagonal(scenario_.disturbance_matrix, i, x);
      dx.tail(m) += g.cwiseProduct(u) + d.cwiseProduct(w[at]);
      return dx;
    };
    auto& x = states_[static_cast<std::size_t>(i)];
    x = rk4_step(rhs, t_, SmallVec(x), dt);
  }
  ++k_;
  t_ = static_cast<double>(k_) * dt;
  evaluate_time_terms();
}

}  // namespace kairos::plant
