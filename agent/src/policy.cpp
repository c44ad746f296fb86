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

}  // namespace kairos::agent
