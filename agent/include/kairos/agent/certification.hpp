#pragma once
// Certified hand-over: a learned critic replaces the one in charge of the
// policy only when checks computable from the agent's own data pass.
//   bowl      grad V(chi) . chi > 0 (the gradient points outward) and
//             V(chi) > V(0) at every probe point with ||chi|| >= radius_min
//             (probes: the measured chi of the replay windows and of the recent
//             closed loop, and the same points scaled by 0.5 and 2)
//   residual  the normalised Bellman residuals of the replay stack are small:
//             rms(delta_k / mu_k) <= residual_tolerance * rms(rho_k / mu_k)
//   decrease  the value decreases along the recently measured closed loop:
//             V(chi(t)) < V(chi(t - T)) in at least decrease_fraction of the
//             recent windows that start outside radius_min
//   trust     the new policy stays near the one in charge on the recent
//             closed loop: max_l |u_new,l - u_now,l| / u_bar_l <= policy_trust
//             (a trust region: one hand-over cannot swing the policy far)
#include <functional>
#include <string>
#include <vector>

#include "kairos/agent/critic.hpp"
#include "kairos/agent/off_policy.hpp"

namespace kairos::agent {

struct CertificationLimits {
  double radius_min = 1.0;
  double residual_tolerance = 0.2;
  double decrease_fraction = 0.9;
  double policy_trust = 0.1;
};

struct Certificate {
  bool accepted = false;
  std::string reason;  ///< empty when accepted
  double outward_min = 0.0;        ///< min over probes of grad V . chi / ||chi||^2
  double residual_ratio = 0.0;     ///< rms(delta/mu) / rms(rho/mu)
  double decrease_share = 0.0;     ///< share of recent windows along which V fell
  double policy_change = 0.0;      ///< max |u_new - u_now| / u_bar on the recent closed loop
};

/// The refusal texts shared by every certification path ("" when within the limit).
std::string residual_refusal(double residual_ratio, double tolerance);
std::string trust_region_refusal(double policy_change, double trust);

/// `recent` is the recent closed-loop chi, one per step, oldest first;
/// `window_steps` the Bellman window in steps.
/// `policy_change(w)` is the trust measure of candidate weights `w` (see above).
Certificate certify(const CriticBasis& basis, const Vec& weights, const std::vector<OffPolicySample>& stack,
                    const std::vector<Vec>& probes, const std::vector<Vec>& recent, int window_steps,
                    const CertificationLimits& limits, const std::function<double(const Vec&)>& policy_change = nullptr);

}  // namespace kairos::agent
