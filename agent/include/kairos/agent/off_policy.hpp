#pragma once
// Exploration-compensated (off-policy) integral Bellman residual: learning
// the value of a target policy pi from data that another (behaviour) policy
// produced, with the neighbours' inputs removed as well.
//
// Over a window [t - T, t], with u the agent's applied command, G = kappa_i g_i,
// and n = G_iN u_N = -sum_j a_ij g_j u_j the neighbours' applied inputs in chi_i'
// (eq. X_dynamics_final):
//
//   V(chi(t)) - V(chi(t-T)) = int grad V^T (F + G pi) + int grad V^T [G (u - pi) + n] + int grad V^T D nu
//
// and for the target policy grad V^T (F + G pi) = -(Q_ii + U(pi)) (its Bellman
// equation on the local dynamics without neighbour inputs). With V = W^T phi:
//
//   delta = W^T Delta psi + rho,
//   Delta psi = phi(chi(t)) - phi(chi(t-T)) - int dphi/dchi [G (u - pi(chi)) + n] dtau,
//   rho       = int Q_ii(chi) + U(pi(chi)) dtau,
//
// exact up to quadrature and the unknown disturbance term int grad V^T D nu
// (no adversarial terms: nu is not measured). The samples stay valid for any
// target policy: when pi changes, they are evaluated again from the stored
// window.
#include <functional>
#include <vector>

#include "kairos/agent/cost.hpp"
#include "kairos/agent/critic.hpp"
#include "kairos/linalg.hpp"

namespace kairos::agent {

/// What one step of a window records.
struct WindowPoint {
  SmallVec chi;              ///< chi_i(k)
  SmallVec command;          ///< u applied over [t_k, t_k+1) (the behaviour)
  SmallVec input_gain;       ///< diag of G_ii = kappa_i g_i(x_i(k))
  SmallVec neighbour_drive;  ///< n(k) = -sum_j a_ij g_j(x_j(k)) u_j(k), an n-vector
};

struct OffPolicySample {
  Vec delta_psi;
  double rho = 0.0;
};

/// The target policy: chi, diag G -> u.
using TargetPolicy = std::function<SmallVec(const SmallVec& chi, const SmallVec& input_gain)>;

/// Delta psi and rho of one window of `points` (T = (points - 1) dt), trapezoid rule.
OffPolicySample off_policy_sample(const CriticBasis& basis, const std::vector<WindowPoint>& points, double dt,
                                  const TargetPolicy& target, const StatePenalty& penalty, const Vec& u_bar,
                                  const Vec& r);

}  // namespace kairos::agent
