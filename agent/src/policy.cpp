#include "kairos/agent/policy.hpp"

#include <algorithm>
#include <cmath>

namespace kairos::agent {

Vec policy_argument(const Vec& u_bar, const Vec& r, const Mat& g, const Vec& grad_v) {
  return 0.5 * (g.transpose() * grad_v).cwiseQuotient(r.cwiseProduct(u_bar));
}

Vec saturate(const Vec& u_bar, const Vec& z) {
  Vec u(z.size());
  for (Eigen::Index l = 0; l < z.size(); ++l) {
    const double zc = std::clamp(z(l), -kTanhArgumentBound, kTanhArgumentBound);
    u(l) = -u_bar(l) * std::tanh(zc);
  }
  return u;
}

Vec saturated_policy(const Vec& u_bar, const Vec& r, const Mat& g, const Vec& grad_v) {
  return saturate(u_bar, policy_argument(u_bar, r, g, grad_v));
}

Vec adversary_estimate(double gamma, const Vec& t_diag, const Mat& b, const Vec& grad_v) {
  return (b.transpose() * grad_v).cwiseQuotient(t_diag) / (2.0 * gamma * gamma);
}

}  // namespace kairos::agent
