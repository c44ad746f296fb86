#include "kairos/agent/policy_iteration.hpp"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <limits>

namespace kairos::agent {

std::optional<PolicyEvaluation> evaluate_policy(const std::vector<OffPolicySample>& samples) {
  if (samples.empty()) return std::nullopt;
  const auto K = samples.front().delta_psi.size();
  const auto rows = static_cast<Eigen::Index>(samples.size());
  if (rows < K) return std::nullopt;
  Mat a(rows, K);
  Vec b(rows);
  for (Eigen::Index w = 0; w < rows; ++w) {
    const auto& s = samples[static_cast<std::size_t>(w)];
    const double weight = 1.0 / (1.0 + std::abs(s.rho));
    a.row(w) = weight * s.delta_psi.transpose();
    b(w) = -weight * s.rho;
  }
  PolicyEvaluation e;
  e.windows = static_cast<int>(rows);
  // Informativity: the weighted regressors with unit columns (invariant to the weights' units).
  Vec col_norm = a.colwise().norm().transpose();
  if (!(col_norm.minCoeff() > 0)) return std::nullopt;
  const Mat an = a * col_norm.cwiseInverse().asDiagonal();
  const Vec sv = Eigen::JacobiSVD<Mat>(an).singularValues();
  e.inverse_condition = sv(sv.size() - 1) / sv(0);
  e.weights = col_norm.cwiseInverse().asDiagonal() * an.colPivHouseholderQr().solve(b);
  const double rb = b.norm();
  e.residual_ratio = rb > 0 ? (a * e.weights - b).norm() / rb : std::numeric_limits<double>::infinity();
  return e;
}

double velocity_weight_cap(double margin, double dt, const Vec& u_bar, const Vec& r, const Vec& gain_bound,
                           const Vec& velocity_scale) {
  double cap = std::numeric_limits<double>::infinity();
  for (Eigen::Index l = 0; l < u_bar.size(); ++l) {
    const double kz = 1.0 / (2.0 * u_bar(l) * r(l));
    const double g2 = gain_bound(l) * gain_bound(l);
    cap = std::min(cap, margin * velocity_scale(l) * velocity_scale(l) / (2.0 * dt * u_bar(l) * kz * g2));
  }
  return cap;
}

BowlProjection project_to_bowl(const Vec& w, double c_max) {
  BowlProjection p;
  if (w.size() != 3 || !w.allFinite()) {
    p.refusal = "not a bowl: the fit is not a finite [a, b, c]";
    return p;
  }
  if (!(w(0) > 0) || !(w(2) > 0)) {
    p.refusal = std::string("not a bowl: the fitted ") + (w(0) > 0 ? "velocity" : "position") +
                " weight is not positive";
    return p;
  }
  p.weights = w;
  if (p.weights(2) > c_max) {
    p.weights(2) = c_max;
    p.capped = true;
  }
  const double bmax = 0.98 * 2.0 * std::sqrt(p.weights(0) * p.weights(2));
  p.weights(1) = std::clamp(p.weights(1), -bmax, bmax);
  return p;
}

double damping_ratio(const Vec& weights, double gain, double r, double s_p, double s_v) {
  const double b = weights(1), c = weights(2);
  if (!(b > 0)) return std::numeric_limits<double>::infinity();
  return gain * (c / (s_v * s_v)) / std::sqrt(2.0 * r * b / (s_p * s_v));
}

}  // namespace kairos::agent
