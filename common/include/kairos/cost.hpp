#pragma once
// The running cost of the local graphical game (eq. graphical_game_cost):
// what each agent's critic values and what every run accounts as
// J_i = int Q_ii(chi_i) + U(u_i) dt (telemetry cost<i>, summary.json cost).
#include "kairos/linalg.hpp"
#include "kairos/scenario.hpp"

namespace kairos {

/// Saturation-compatible utility (eq. sat_utility_hji), closed form:
///   U(u) = sum_l 2 ubar_l r_l int_0^{u_l} atanh(s/ubar_l) ds
///        = sum_l ubar_l^2 r_l [ (1+x) log(1+x) + (1-x) log(1-x) ],  x = u_l/ubar_l.
/// +inf when some |u_l| > ubar_l.
double saturated_utility(const SmallVec& u, const SmallVec& u_bar, const SmallVec& r);

/// dU/du = 2 U_bar R atanh(U_bar^-1 u) (eq. utility_gradient_hji).
SmallVec saturated_utility_gradient(const SmallVec& u, const SmallVec& u_bar, const SmallVec& r);

/// Two-power state penalty (eq. predefined_time_Qii_design):
///   Q_ii(chi) = chi^T Q chi + lambda_x kappa1 ||chi||^(2 gamma1) + lambda_x kappa2 ||chi||^(2 nu),
///   nu = (gamma2 + 1)/2.
struct StatePenalty {
  Vec q;  ///< diag of Q_i
  double lambda_x = 0.0;
  double kappa1 = 1.0, kappa2 = 1.0;
  double gamma1 = 0.65, nu = 1.35;
  double operator()(const SmallVec& chi) const;
};

/// The scenario's Q_ii with the deadline design's lambda_x.
StatePenalty state_penalty(const Scenario& scenario, double lambda_x);

}  // namespace kairos
