#pragma once
// The planned transient: the first seconds of a run, where the formation
// error is large and more than 99 % of J_i accrues, are planned from what the
// agent knows without a model of its drift — its own running cost Q_ii and
// the kinematic identity d/dt chi_p = chi_v of the coordination error.
//
// Sliding along the line chi_v = -r chi_p, the error decays as
//   chi_p(t) = e^{-r t} chi_p(0),  chi_v(t) = -r chi_p(t),
// and the state cost of the way in has the closed form (sliding_cost)
//   J(r) = A (1 - e^{-2 r H}) / (2 r)                         A = sum_l (q_p,l + r^2 q_v,l) chi_p,l(0)^2
//        + B (1 - e^{-2 gamma1 r H}) / (2 gamma1 r)           B = lambda_x kappa1 |chi(0)|^(2 gamma1)
//        + C (1 - e^{-2 nu r H}) / (2 nu r)                   C = lambda_x kappa2 |chi(0)|^(2 nu)
// with |chi(0)| = |chi_p(0)| sqrt(1 + r^2). Each term is log-convex in log r,
// so J has one minimum, the planned slope (planned_slope). A quadratic_bowl
// critic whose greedy policy slides on that line (transient_critic) is in
// charge from the first step; the in-run learner improves on it after the
// transient as on any critic in charge (docs/learning.md, "Episode to episode").
//
// Measured on paper-learned (C4): the predicted J_i is within 2-5 % of the
// measured one at slopes 0.48-1.2 1/s; the residual is the reaching phase
// and the control utility, which the plan leaves out.
#include <optional>

#include "kairos/cost.hpp"
#include "kairos/linalg.hpp"

namespace kairos::agent {

/// State cost of sliding in from chi_p(0) along chi_v = -slope chi_p over
/// [0, horizon] (closed form above). chi_p0 has the position part (m).
double sliding_cost(const StatePenalty& q, const Vec& chi_p0, double slope, double horizon);

/// The slope r > 0 that minimises sliding_cost (golden section on log r in
/// [1e-3, 1e3]; one minimum, see above).
double planned_slope(const StatePenalty& q, const Vec& chi_p0, double horizon);

/// quadratic_bowl weights [a, b, c] whose greedy policy slides on
/// chi_v = -slope chi_p: the policy's velocity gradient b p_bar + 2c v_bar
/// vanishes on v_bar = -(b/2c) p_bar, i.e. chi_v = -(b/2c)(s_v/s_p) chi_p, so
/// b = 2c slope s_p / s_v; c = c_fraction * c_max (below the sampled-data
/// gain cap), a from the bowl margin |b| = margin * 2 sqrt(a c).
Vec transient_critic(double slope, double c_max, double s_p, double s_v, double c_fraction = 0.5, double margin = 0.9);

/// The realised transient of a run from the agent's own chi_i: the slope r of
/// the least-squares fit chi_v ~ -r chi_p over the samples on the way in
/// (radius < |chi| <= 0.8 |chi(0)|, before |chi| first enters the radius;
/// the reaching phase of the first 20 % is left out).
class TransientObserver {
 public:
  explicit TransientObserver(double radius = 1.0) : radius_(radius) {}
  void add(const SmallVec& chi);
  /// None before enough of the way in was seen (fewer than 10 samples).
  std::optional<double> slope() const;
  const Vec& initial_position_error() const { return chi_p0_; }

  // Its whole state, for checkpoints.
  struct State {
    Vec chi_p0;
    double chi0_norm = -1, sum_pv = 0, sum_pp = 0;
    long samples = 0;
    bool entered = false;
  };
  State state() const { return {chi_p0_, chi0_norm_, sum_pv_, sum_pp_, samples_, entered_}; }
  void restore(const State& s);

 private:
  double radius_;
  Vec chi_p0_;
  double chi0_norm_ = -1, sum_pv_ = 0, sum_pp_ = 0;
  long samples_ = 0;
  bool entered_ = false;
};

}  // namespace kairos::agent
