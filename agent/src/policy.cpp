#include "kairos/agent/policy.hpp"

#include <algorithm>
#include <cmath>

namespace kairos::agent {

SmallVec policy_argument(const SmallVec& u_bar, const SmallVec& r, const SmallMat& g, const SmallVec& grad_v) {
  SmallVec gt_grad(g.cols());
  gt_grad.noalias() = g.transpose() * grad_v;
  return 0.5 * gt_grad.cwiseQuotient(r.cwiseProduct(u_bar));
}

SmallVec saturate(const SmallVec& u_bar, const SmallVec& z) {
  SmallVec u(z.size());
  for (Eigen::Index l = 0; l < z.size(); ++l) {
    const double zc = std::clamp(z(l), -kTanhArgumentBound, kTanhArgumentBound);
    u(l) = -u_bar(l) * std::tanh(zc);
  }
  return u;
}

SmallVec saturated_policy(const SmallVec& u_bar, const SmallVec& r, const SmallMat& g, const SmallVec& grad_v) {
  return saturate(u_bar, policy_argument(u_bar, r, g, grad_v));
}

SmallVec adversary_estimate(double gamma, const SmallVec& t_diag, const SmallMat& b, const SmallVec& grad_v) {
  SmallVec bt_grad(b.cols());
  bt_grad.noalias() = b.transpose() * grad_v;
  return bt_grad.cwiseQuotient(t_diag) / (2.0 * gamma * gamma);
}

double adversary_cost(double gamma, const SmallVec& t_diag, double scale, const SmallVec& disturbance_gain,
                      const SmallVec& input_gain, const SmallVec& grad_v) {
  // (B^T grad V)_l: the l-th velocity entry of grad V times the l-th gain
  // (D's for l < m, G's after), as in velocity_channel_matrix.
  const Eigen::Index m = input_gain.size(), velocity = grad_v.size() - m;
  const double inv = 1.0 / (2.0 * gamma * gamma);
  double total = 0.0;
  for (Eigen::Index l = 0; l < 2 * m; ++l) {
    const double gain = scale * (l < m ? disturbance_gain(l) : input_gain(l - m));
    const double varpi = gain * grad_v(velocity + l % m) / t_diag(l) * inv;
    total += varpi * varpi * t_diag(l);
  }
  return gamma * gamma * total;
}

}  // namespace kairos::agent
