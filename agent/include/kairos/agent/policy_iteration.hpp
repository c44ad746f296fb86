#pragma once
// One policy-iteration step on the replay stack, for the structured quadratic
// critic (critic.hpp, basis quadratic_bowl: V = a|p_bar|^2 + b p_bar.v_bar + c|v_bar|^2).
//
//   evaluation   the weights W of the policy mu in charge from the stored
//                windows' off-policy samples (off_policy.hpp), by weighted
//                batch least squares on the integral Bellman equation
//                  W^T Delta psi_w = -rho_w,   row weight 1 / (1 + |rho_w|)
//                (a relative Bellman error: the large saturated-transient
//                windows do not dominate the fit);
//   improvement  the candidate is the fitted value itself: its greedy policy
//                -U_bar tanh(1/2 R^-1 U_bar^-1 G^T grad V) is the improved one
//                (a Kleinman step), after the structural projection below.
//
// Structure of a certifiable candidate (research note, measured there):
//   bowl              a > 0, c > 0, |b| <= 0.98 * 2 sqrt(a c)  (positive definite with a margin)
//   sampled-data gain the velocity loop chi_v' = G u with u = -U_bar tanh(z), z = k_z G dV/dchi_v,
//                     k_z = 1/(2 U_bar R), has the gain G^2 U_bar k_z 2c / s_v^2 <= G_bar^2 U_bar k_z 2c / s_v^2;
//                     a zero-order hold of Ts carries it out only when Ts * gain < 1, so
//                     c <= margin * s_v^2 / (2 Ts U_bar k_z G_bar^2)   with G_bar = kappa_i * max g_i;
//   position feedback b >= fraction * 2 sqrt(a c)
#include <optional>
#include <string>
#include <vector>

#include "kairos/agent/off_policy.hpp"
#include "kairos/linalg.hpp"

namespace kairos::agent {

struct PolicyEvaluation {
  Vec weights;                      ///< the least-squares W (before any projection)
  double residual_ratio = 0.0;      ///< rms(weighted residual) / rms(weighted rho)
  double inverse_condition = 0.0;   ///< sigma_min / sigma_max of the column-normalised weighted regressors
  int windows = 0;
};

/// Weighted least squares W for the samples; nullopt when there are fewer
/// samples than weights.
std::optional<PolicyEvaluation> evaluate_policy(const std::vector<OffPolicySample>& samples);

/// The largest c (velocity weight of quadratic_bowl) that the sampled-data
/// gain limit allows: margin * min_l s_v,l^2 / (2 Ts u_bar_l k_z,l G_bar_l^2), k_z,l = 1/(2 u_bar_l r_l).
double velocity_weight_cap(double margin, double dt, const Vec& u_bar, const Vec& r, const Vec& gain_bound,
                           const Vec& velocity_scale);

/// Damping ratio of the closed loop near chi = 0 under the greedy policy of
/// quadratic_bowl weights [a, b, c], on one axis with input gain G:
/// linearised, u = -U_bar k_z G (b chi_p/(s_p s_v) + 2c chi_v/s_v^2), k_z = 1/(2 U_bar R),
/// so chi_p'' = G u gives omega^2 = G^2 b/(2R s_p s_v), 2 zeta omega = G^2 c/(R s_v^2):
///   zeta = G (c / s_v^2) / sqrt(2 R b / (s_p s_v)).
/// A small zeta rings after every disturbance (measured: a candidate at
/// zeta = 0.3 raised its agent's cost 1.4x on a random 8-follower graph).
/// +inf when b <= 0 (no position feedback: refused elsewhere).
double damping_ratio(const Vec& weights, double gain, double r, double s_p, double s_v);

/// [a, b, c] projected onto the certifiable set: c capped at c_max, then
/// |b| <= 0.98 * 2 sqrt(a c). Returns an explanation instead when a or c is
/// not positive (no projection makes a saddle a bowl honestly).
struct BowlProjection {
  Vec weights;
  std::string refusal;  ///< empty when projected
  bool capped = false;  ///< c was reduced to the cap
};
BowlProjection project_to_bowl(const Vec& weights, double c_max);

}  // namespace kairos::agent
