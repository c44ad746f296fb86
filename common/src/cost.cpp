#include "kairos/cost.hpp"

#include <cmath>
#include <limits>

namespace kairos {

double saturated_utility(const SmallVec& u, const SmallVec& u_bar, const SmallVec& r) {
  double total = 0.0;
  for (Eigen::Index l = 0; l < u.size(); ++l) {
    const double x = u(l) / u_bar(l);
    const double ax = std::abs(x);
    if (ax > 1.0) return std::numeric_limits<double>::infinity();
    const double bracket = ax == 1.0 ? 2.0 * std::log(2.0)
                                     : (1.0 + x) * std::log1p(x) + (1.0 - x) * std::log1p(-x);
    total += u_bar(l) * u_bar(l) * r(l) * bracket;
  }
  return total;
}

SmallVec saturated_utility_gradient(const SmallVec& u, const SmallVec& u_bar, const SmallVec& r) {
  SmallVec g(u.size());
  for (Eigen::Index l = 0; l < u.size(); ++l) g(l) = 2.0 * u_bar(l) * r(l) * std::atanh(u(l) / u_bar(l));
  return g;
}

double StatePenalty::operator()(const SmallVec& chi) const {
  const double n2 = chi.squaredNorm();
  double v = chi.cwiseAbs2().dot(q);
  if (lambda_x > 0.0 && n2 > 0.0) v += lambda_x * (kappa1 * std::pow(n2, gamma1) + kappa2 * std::pow(n2, nu));
  return v;
}

StatePenalty state_penalty(const Scenario& s, double lambda_x) {
  return {s.cost.q, lambda_x, s.cost.kappa1, s.cost.kappa2, s.learning.gamma1, 0.5 * (s.learning.gamma2 + 1.0)};
}

}  // namespace kairos
