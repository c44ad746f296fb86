#include "kairos/agent/certification.hpp"

#include <cmath>
#include <limits>

#include "kairos/agent/bellman.hpp"
#include "kairos/agent/replay_stack.hpp"

namespace kairos::agent {

Certificate certify(const CriticBasis& basis, const Vec& w, const std::vector<OffPolicySample>& stack,
                    const std::vector<Vec>& probes, const std::vector<Vec>& recent, int window_steps,
                    const CertificationLimits& lim, const std::function<double(const Vec&)>& policy_change) {
  Certificate c;
  if (!w.allFinite()) {
    c.reason = "non-finite weights";
    return c;
  }
  Vec phi;
  Mat jac;
  const Vec zero = Vec::Zero(basis.input_dimension());
  const double v0 = w.dot(basis.features(zero));
  c.outward_min = std::numeric_limits<double>::infinity();
  int checked = 0;
  for (const auto& p0 : probes)
    for (double scale : {0.5, 1.0, 2.0}) {
      const Vec p = scale * p0;
      const double n2 = p.squaredNorm();
      if (n2 < lim.radius_min * lim.radius_min) continue;
      basis.evaluate(p, phi, jac);
      const double outward = (jac.transpose() * w).dot(p) / n2;
      c.outward_min = std::min(c.outward_min, outward);
      ++checked;
      if (!(outward > 0.0) || !(w.dot(phi) > v0)) {
        c.reason = "not a bowl: at ||chi|| = " + std::to_string(std::sqrt(n2)) +
                   (outward > 0.0 ? " the value is below V(0)" : " the gradient points inward");
        return c;
      }
    }
  if (checked == 0) {
    c.reason = "no probe point outside the terminal radius";
    return c;
  }
  double num = 0, den = 0;
  for (const auto& s : stack) {
    const double mu = regressor_norm(s.delta_psi);
    const double d = bellman_residual(w, s.delta_psi, s.rho) / mu;
    num += d * d;
    den += (s.rho / mu) * (s.rho / mu);
  }
  c.residual_ratio = den > 0 ? std::sqrt(num / den) : std::numeric_limits<double>::infinity();
  if (c.reason = residual_refusal(c.residual_ratio, lim.residual_tolerance); !c.reason.empty()) return c;
  int windows = 0, fell = 0;
  for (std::size_t k = static_cast<std::size_t>(window_steps); k < recent.size(); k += static_cast<std::size_t>(window_steps)) {
    const Vec& a = recent[k - static_cast<std::size_t>(window_steps)];
    if (a.norm() < lim.radius_min) continue;
    ++windows;
    if (w.dot(basis.features(recent[k])) < w.dot(basis.features(a))) ++fell;
  }
  c.decrease_share = windows > 0 ? static_cast<double>(fell) / windows : 1.0;
  if (c.decrease_share < lim.decrease_fraction) {
    c.reason = "the value does not decrease along the recent closed loop (" + std::to_string(fell) + " of " +
               std::to_string(windows) + " windows)";
    return c;
  }
  if (policy_change) {
    c.policy_change = policy_change(w);
    if (c.reason = trust_region_refusal(c.policy_change, lim.policy_trust); !c.reason.empty()) return c;
  }
  c.accepted = true;
  return c;
}

std::string residual_refusal(double ratio, double tolerance) {
  if (ratio <= tolerance) return "";
  return "Bellman residual too large: rms ratio " + std::to_string(ratio) + " > " + std::to_string(tolerance);
}

std::string trust_region_refusal(double change, double trust) {
  if (change <= trust) return "";
  return "outside the trust region: the policy would change by " + std::to_string(change) + " of u_bar (> " +
         std::to_string(trust) + ")";
}

}  // namespace kairos::agent
