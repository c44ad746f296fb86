#pragma once
// The integral Bellman-Isaacs residual over the window [t - T_i, t]
// (Section III-C):
//   Delta phi(t) = phi(chi(t)) - phi(chi(t - T_i))
//   rho(t)       = int_{t-T_i}^t r_hat(tau) d tau            (trapezoid rule on the step grid)
//   delta(t)     = W^T Delta phi(t) + rho(t)
#include <vector>

#include "kairos/linalg.hpp"

namespace kairos::agent {

class BellmanWindow {
 public:
  /// `window_steps` = T_i / Ts samples per window (the window holds one more).
  BellmanWindow(int window_steps, int basis_size, double dt);

  /// Appends the sample of the current step.
  void push(const Vec& phi, double running_cost);
  /// True once T_i of history is held.
  bool full() const { return count_ > window_steps_; }
  Vec delta_phi() const;
  void delta_phi(Vec& out) const;  ///< the same, allocating nothing once out has K entries
  double integral() const;
  void clear() { count_ = 0; head_ = 0; }

  int window_steps() const { return window_steps_; }

  // Raw ring contents, for checkpoints.
  const Mat& phi_ring() const { return phi_; }
  const Vec& cost_ring() const { return cost_; }
  int head() const { return head_; }
  int count() const { return count_; }
  /// Puts back a checkpointed ring; throws std::invalid_argument on a size mismatch.
  void restore(const Mat& phi, const Vec& cost, int head, int count);

 private:
  int index(int age) const;  ///< slot of the sample `age` steps ago
  int window_steps_;
  double dt_;
  Mat phi_;    ///< K x (window_steps + 1) ring
  Vec cost_;   ///< window_steps + 1 ring
  int head_ = 0;  ///< next slot to write
  int count_ = 0;
};

inline double bellman_residual(const Vec& weights, const Vec& delta_phi, double rho) {
  return weights.dot(delta_phi) + rho;
}

}  // namespace kairos::agent
