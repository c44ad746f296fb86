#pragma once
// The critic's basis phi(chi) and its Jacobian (Assumption 4):
//   V_hat(chi) = W^T phi(chi),   grad V_hat = (d phi / d chi)^T W.
// The input is normalised first, chi_bar = chi ./ s (Section VI: s = (5, 5, 3, 3)).
//
// Families (scenario field critic.basis):
//   gaussian       phi_k = exp(-||chi_bar - c_k||^2 / sigma_k^2)           (the paper's RBF)
//   gaussian_bowl  phi_k = 1 - exp(-||chi_bar - c_k||^2 / sigma_k^2)       (a bowl for positive W)
//   quadratic      phi = (chi_bar_a chi_bar_b), a <= b, row-major          (contains every x^T P x)
//   quadratic_bowl phi = (|p_bar|^2, p_bar . v_bar, |v_bar|^2), chi_bar = (p_bar, v_bar):
//                  V = a |p_bar|^2 + b p_bar.v_bar + c |v_bar|^2 = chi_bar^T ([[a, b/2], [b/2, c]] (x) I_m) chi_bar,
//                  a bowl (positive definite) exactly when a > 0, c > 0, |b| < 2 sqrt(a c)
#include "kairos/linalg.hpp"
#include "kairos/scenario.hpp"

namespace kairos::agent {

class CriticBasis {
 public:
  explicit CriticBasis(const CriticSpec& spec);

  int size() const { return size_; }
  int input_dimension() const { return static_cast<int>(scale_.size()); }

  /// phi(chi), K entries.
  Vec features(const SmallVec& chi) const;
  /// d phi / d chi, K x n (row k is grad phi_k).
  Mat jacobian(const SmallVec& chi) const;
  /// Both at once (shares the exponentials). Allocates nothing once phi and
  /// jacobian have their sizes (K and K x n).
  void evaluate(const SmallVec& chi, Vec& phi, Mat& jacobian) const;
  /// grad V_hat(chi) = (d phi / d chi)^T W, allocating nothing.
  SmallVec gradient(const SmallVec& chi, const Vec& weights) const;

  CriticSpec::Basis kind() const { return basis_; }
  const Vec& scale() const { return scale_; }

  /// For the quadratic basis: the weights W with W^T phi(chi) = chi^T P chi.
  Vec weights_of_quadratic_form(const Mat& p) const;

 private:
  CriticSpec::Basis basis_;
  Vec scale_;
  Mat centres_;  ///< n x K: column k is c_k (contiguous for the per-centre loop)
  Vec widths_;
  int size_ = 0;
};

}  // namespace kairos::agent
