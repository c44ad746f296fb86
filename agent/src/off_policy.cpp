#include "kairos/agent/off_policy.hpp"

#include <stdexcept>

#include "kairos/input_model.hpp"

namespace kairos::agent {

OffPolicySample off_policy_sample(const CriticBasis& basis, const std::vector<WindowPoint>& points, double dt,
                                  const TargetPolicy& target, const StatePenalty& penalty, const Vec& u_bar,
                                  const Vec& r) {
  if (points.size() < 2) throw std::invalid_argument("off_policy_sample: a window needs at least two points");
  // The applied command and the neighbours' inputs are held over each step
  // (zero-order hold), so each interval [t_k, t_k+1] integrates with the
  // inputs of its left end at both of its nodes: second order for ZOH inputs.
  OffPolicySample s;
  const std::size_t n = points.size();
  std::vector<Vec> phis(n), pis(n);
  std::vector<Mat> jacs(n);
  for (std::size_t k = 0; k < n; ++k) {
    basis.evaluate(points[k].chi, phis[k], jacs[k]);
    pis[k] = target(points[k].chi, points[k].input_gain);
    s.rho += ((k == 0 || k + 1 == n) ? 0.5 : 1.0) * dt *
             (penalty(points[k].chi) + saturated_utility(pis[k], u_bar, r));
  }
  s.delta_psi = phis.back() - phis.front();
  Vec integral = Vec::Zero(basis.size());
  for (std::size_t k = 0; k + 1 < n; ++k) {
    const auto& held = points[k];  // u and n over [t_k, t_k+1)
    for (std::size_t e : {k, k + 1}) {
      const Mat g = velocity_channel_matrix(points[e].input_gain);
      const Vec drive = g * (held.command - pis[e]) + held.neighbour_drive;  // inputs that are not the target policy
      integral += 0.5 * dt * (jacs[e] * drive);
    }
  }
  s.delta_psi -= integral;
  return s;
}

}  // namespace kairos::agent
