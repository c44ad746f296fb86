#include "kairos/agent/critic.hpp"

#include <cmath>
#include <stdexcept>

namespace kairos::agent {

CriticBasis::CriticBasis(const CriticSpec& spec)
    : basis_(spec.basis),
      scale_(spec.normalisation),
      centres_(spec.centres.transpose()),
      widths_(spec.widths) {
  const auto n = scale_.size();
  size_ = basis_ == CriticSpec::Basis::Quadratic       ? static_cast<int>(n * (n + 1) / 2)
          : basis_ == CriticSpec::Basis::QuadraticBowl ? 3
                                                       : static_cast<int>(centres_.cols());
  if (basis_ == CriticSpec::Basis::QuadraticBowl && n % 2 != 0)
    throw std::invalid_argument("critic: the quadratic_bowl basis needs chi = (position, velocity) of even dimension");
}

void CriticBasis::evaluate(const SmallVec& chi, Vec& phi, Mat& jac) const {
  const auto n = scale_.size();
  if (chi.size() != n) throw std::invalid_argument("critic: chi has the wrong dimension");
  const SmallVec x = chi.cwiseQuotient(scale_);
  phi.resize(size_);
  jac.resize(size_, n);
  if (basis_ == CriticSpec::Basis::QuadraticBowl) {
    // phi = (|p_bar|^2, p_bar . v_bar, |v_bar|^2), chi_bar = (p_bar, v_bar)
    const Eigen::Index m = n / 2;
    phi(0) = x.head(m).squaredNorm();
    phi(1) = x.head(m).dot(x.tail(m));
    phi(2) = x.tail(m).squaredNorm();
    jac.setZero();
    for (Eigen::Index l = 0; l < m; ++l) {
      jac(0, l) = 2.0 * x(l) / scale_(l);
      jac(1, l) = x(m + l) / scale_(l);
      jac(1, m + l) = x(l) / scale_(m + l);
      jac(2, m + l) = 2.0 * x(m + l) / scale_(m + l);
    }
    return;
  }
  if (basis_ == CriticSpec::Basis::Quadratic) {
    jac.setZero();
    int k = 0;
    for (Eigen::Index a = 0; a < n; ++a)
      for (Eigen::Index b = a; b < n; ++b, ++k) {
        phi(k) = x(a) * x(b);
        jac(k, a) += x(b) / scale_(a);
        jac(k, b) += x(a) / scale_(b);
      }
    return;
  }
  const bool gaussian = basis_ == CriticSpec::Basis::Gaussian;
  const double sign = gaussian ? 1.0 : -1.0;
  // Plain loops over n (a third of a fixed-critic step is this basis). The
  // squared norm stays Eigen's, on aligned storage as a SmallVec's, so its
  // sums are the same bit for bit.
  alignas(16) double d[kMaxStateDim];
  const double* xs = x.data();
  const double* s = scale_.data();
  double* J = jac.data();
  const Eigen::Index K = size_;
  for (Eigen::Index k = 0; k < K; ++k) {
    const double* c = centres_.data() + k * n;
    for (Eigen::Index l = 0; l < n; ++l) d[l] = xs[l] - c[l];
    const double s2 = widths_(k) * widths_(k);
    const double g = std::exp(-Eigen::Map<const Vec>(d, n).squaredNorm() / s2);
    phi(k) = gaussian ? g : 1.0 - g;
    // d/d chi of exp(-||chi./s - c||^2/sigma^2) = g * (-2 (chi_bar - c) / sigma^2) ./ s
    const double f = sign * g * (-2.0 / s2);
    for (Eigen::Index l = 0; l < n; ++l) J[k + l * K] = f * (d[l] / s[l]);  // column-major K x n
  }
}

SmallVec CriticBasis::gradient(const SmallVec& chi, const Vec& w) const {
  const auto n = scale_.size();
  if (chi.size() != n || w.size() != size_) throw std::invalid_argument("critic: chi or the weights have the wrong dimension");
  const SmallVec x = chi.cwiseQuotient(scale_);
  SmallVec g = SmallVec::Zero(n);
  if (basis_ == CriticSpec::Basis::QuadraticBowl) {
    // d/dp_l = (2a p_bar_l + b v_bar_l) / s_l,  d/dv_l = (b p_bar_l + 2c v_bar_l) / s_{m+l}
    const Eigen::Index m = n / 2;
    for (Eigen::Index l = 0; l < m; ++l) {
      g(l) = (2.0 * w(0) * x(l) + w(1) * x(m + l)) / scale_(l);
      g(m + l) = (w(1) * x(l) + 2.0 * w(2) * x(m + l)) / scale_(m + l);
    }
    return g;
  }
  if (basis_ == CriticSpec::Basis::Quadratic) {
    int k = 0;
    for (Eigen::Index a = 0; a < n; ++a)
      for (Eigen::Index b = a; b < n; ++b, ++k) {
        g(a) += w(k) * x(b) / scale_(a);
        g(b) += w(k) * x(a) / scale_(b);
      }
    return g;
  }
  const double sign = basis_ == CriticSpec::Basis::Gaussian ? 1.0 : -1.0;
  SmallVec d(n);
  for (int k = 0; k < size_; ++k) {
    d = x - centres_.col(k);
    const double s2 = widths_(k) * widths_(k);
    g += (w(k) * sign * std::exp(-d.squaredNorm() / s2) * (-2.0 / s2)) * d;
  }
  return g.cwiseQuotient(scale_);
}

Vec CriticBasis::features(const SmallVec& chi) const {
  Vec phi;
  Mat jac;
  evaluate(chi, phi, jac);
  return phi;
}

Mat CriticBasis::jacobian(const SmallVec& chi) const {
  Vec phi;
  Mat jac;
  evaluate(chi, phi, jac);
  return jac;
}

Vec CriticBasis::weights_of_quadratic_form(const Mat& p) const {
  if (basis_ != CriticSpec::Basis::Quadratic) throw std::logic_error("weights_of_quadratic_form: not a quadratic basis");
  const auto n = scale_.size();
  Vec w(size_);
  int k = 0;
  for (Eigen::Index a = 0; a < n; ++a)
    for (Eigen::Index b = a; b < n; ++b, ++k) {
      // chi^T P chi = sum_a P_aa chi_a^2 + sum_{a<b} 2 P_ab chi_a chi_b, chi_a = s_a chi_bar_a
      const double coeff = (a == b ? p(a, a) : p(a, b) + p(b, a));
      w(k) = coeff * scale_(a) * scale_(b);
    }
  return w;
}

}  // namespace kairos::agent
