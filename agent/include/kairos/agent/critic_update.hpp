#pragma once
// The two-power critic update with experience replay (eq. irl_update_new):
//
//   W' = -alpha_c { psi [k1 |delta|^g1 sgn delta + k2 |delta|^g2 sgn delta]
//                 + sum_k psi_k [k1r |delta_k|^g1 sgn delta_k + k2r |delta_k|^g2 sgn delta_k] }
//
// which is the gradient flow W' = -alpha_c grad E(W) of the convex residual
// objective
//
//   E(W) = sum_terms k1 |delta|^(g1+1) / ((g1+1) mu) + k2 |delta|^(g2+1) / ((g2+1) mu),
//   delta = W^T Delta phi + rho,  mu = 1 + Delta phi^T Delta phi.
//
// Integration over one step h = alpha_c Ts (scenario learning.integrator.scheme):
//   euler     W+ = W - h grad E(W)                       (literal; overflows for large alpha_c)
//   proximal  W+ = argmin_V E(V) + ||V - W||^2 / (2 h)   (implicit Euler; unconditionally stable:
//             E(W+) <= E(W) for every h), solved by damped Newton iterations.
#include <vector>

#include "kairos/linalg.hpp"
#include "kairos/two_power.hpp"

namespace kairos::agent {

/// The residuals of a ResidualObjective at one point W, with their powers:
/// what the value computes and the gradient and Hessian at the same point
/// reuse (a damped Newton iteration evaluates all three at each iterate).
struct ResidualPowers {
  Eigen::Index dimension = 0;  ///< of W
  std::vector<double> delta;   ///< delta_q = W^T Delta phi_q + rho_q
  std::vector<double> power1;  ///< |delta_q|^g1
  std::vector<double> power2;  ///< |delta_q|^g2
};

class ResidualObjective {
 public:
  explicit ResidualObjective(const TwoPowerExponents& exponents) : e_(exponents) {}

  /// Removes every term; their storage stays, so that rebuilding the same
  /// number of terms every step allocates nothing.
  void clear() { count_ = 0; }
  /// Adds one residual delta = W^T delta_phi + rho with gains (k1, k2).
  void add(const Vec& delta_phi, double rho, double k1, double k2);
  int terms() const { return count_; }

  double value(const Vec& w) const;
  /// E(W), keeping the residuals and their powers at W in `at` (its storage
  /// is reused: no allocation once it has held as many terms).
  double value(const Vec& w, ResidualPowers& at) const;
  /// grad E and the Hessian at the point `at` was filled for by value();
  /// the powers there give |delta|^(g-1) = |delta|^g / |delta| with no
  /// further logarithm or exponential (the floor's power is one pow).
  void gradient(const ResidualPowers& at, Vec& out) const;
  void hessian(const ResidualPowers& at, Mat& out, double floor = 1e-9) const;
  /// grad E (eq. irl_objective_gradient_basic with the gains).
  Vec gradient(const Vec& w) const;
  void gradient(const Vec& w, Vec& out) const;
  /// Hessian with |delta|^(g1-1) evaluated at max(|delta|, floor): an
  /// over-estimate near delta = 0, where the true one is unbounded.
  void hessian(const Vec& w, Mat& out, double floor = 1e-9) const;

 private:
  struct Term {
    Vec delta_phi;
    double rho, mu, k1, k2;
  };
  TwoPowerExponents e_;
  std::vector<Term> terms_;  ///< the first count_ are in use
  int count_ = 0;
};

/// Buffers of the updates below: reused, they make an update allocate
/// nothing once they have the weights' size.
struct CriticUpdateWorkspace {
  ResidualPowers at, trial;  ///< at the iterate, at the line search's candidate
  Vec grad, dir, candidate;
  Mat hessian;
  Eigen::LDLT<Mat> ldlt;
};

Vec euler_update(const ResidualObjective& objective, const Vec& w, double step);
void euler_update(const ResidualObjective& objective, const Vec& w, double step, Vec& out, CriticUpdateWorkspace& ws);

/// Returns argmin_V E(V) + ||V - W||^2 / (2 step), to within `iterations`
/// damped Newton steps; every iterate lowers the proximal objective.
Vec proximal_update(const ResidualObjective& objective, const Vec& w, double step, int iterations);
/// The same into `out` (which must not be `w`).
void proximal_update(const ResidualObjective& objective, const Vec& w, double step, int iterations, Vec& out,
                     CriticUpdateWorkspace& ws);

}  // namespace kairos::agent
