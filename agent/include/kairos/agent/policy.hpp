#pragma once
// The saturated secure policy and the adversary estimates (Section III-A/B):
//
//   u_hat   = -U_bar tanh( 1/2 R^-1 U_bar^-1 G_ii^T grad V )            G_ii = kappa_i g_i
//   varpi_i = 1/(2 gamma^2) T_ii^-1 B_i^T grad V                         B_i  = kappa_i [d_i g_i]
//   varpi_j = 1/(2 gamma^2) T_ij^-1 B_ij^T grad V                        B_ij = [-a_ij d_j  -a_ij g_j]
//
// In double precision tanh(z) rounds to exactly 1 for z > ~19, which would
// break |u| < U_bar; the argument is therefore clipped to +-kTanhArgumentBound,
// where 1 - tanh is ~1.9e-13, so that the bound holds strictly in floating point.
#include "kairos/linalg.hpp"

namespace kairos::agent {

inline constexpr double kTanhArgumentBound = 15.0;

/// The tanh argument 1/2 R^-1 U_bar^-1 G^T grad (before clipping).
SmallVec policy_argument(const SmallVec& u_bar, const SmallVec& r, const SmallMat& g, const SmallVec& grad_v);

/// -U_bar tanh(clip(z)): strictly inside (-U_bar, U_bar) for every finite z.
SmallVec saturate(const SmallVec& u_bar, const SmallVec& z);

/// u_hat for the given gradient.
SmallVec saturated_policy(const SmallVec& u_bar, const SmallVec& r, const SmallMat& g, const SmallVec& grad_v);

/// 1/(2 gamma^2) T^-1 B^T grad V with T = diag(t_diag).
SmallVec adversary_estimate(double gamma, const SmallVec& t_diag, const SmallMat& b, const SmallVec& grad_v);

/// gamma^2 varpi^T T varpi for varpi = adversary_estimate(gamma, t_diag, B, grad_v)
/// with B = [D G] acting on the velocity channels (velocity_channel_matrix of
/// `disturbance_gain` and `input_gain`, each scaled by `scale`): the
/// adversaries' term of r_hat, element by element, with no matrix formed.
double adversary_cost(double gamma, const SmallVec& t_diag, double scale, const SmallVec& disturbance_gain,
                      const SmallVec& input_gain, const SmallVec& grad_v);

}  // namespace kairos::agent
