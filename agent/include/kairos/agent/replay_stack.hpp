#pragma once
// The local experience stack D_i = {(Delta phi_k, rho_k)}, at most M_i samples
// (Section III-C), and its informativity
//   varsigma_i = sigma_min(Psi_i),  Psi_i = [psi_1 ... psi_M],  psi_k = Delta phi_k / (1 + Delta phi_k^T Delta phi_k)
// (zero while fewer than K samples are held).
//
// Selection when full (scenario field learning.replay.selection):
//   fifo         drop the oldest sample
//   first        keep the first M samples, refuse the rest
//   informative  replace the sample whose replacement by the new one raises
//                sigma_min the most; refuse the new one if none does
#include <vector>

#include <Eigen/QR>
#include <Eigen/SVD>

#include "kairos/linalg.hpp"
#include "kairos/scenario.hpp"

namespace kairos::agent {

struct ReplaySample {
  Vec delta_phi;
  double rho = 0.0;
  double time = 0.0;  ///< t_k, the window's end
};

/// psi = Delta phi / (1 + Delta phi^T Delta phi); mu = 1 + Delta phi^T Delta phi.
inline double regressor_norm(const Vec& delta_phi) { return 1.0 + delta_phi.squaredNorm(); }

class ReplayStack {
 public:
  ReplayStack(int capacity, int basis_size, ReplaySpec::Selection selection);

  /// Offers a sample; returns true when it was stored.
  bool offer(ReplaySample sample);

  int size() const { return static_cast<int>(samples_.size()); }
  int capacity() const { return capacity_; }
  const std::vector<ReplaySample>& samples() const { return samples_; }
  /// Puts back checkpointed samples (at most the capacity, each of size K).
  void restore(std::vector<ReplaySample> samples);
  /// Grows by one every time a sample is stored (checkpoint trigger).
  long stored() const { return stored_; }
  /// varsigma = sigma_min(Psi), by an SVD of R in Psi^T = QR.
  double informativity() const;

 private:
  double sigma_min_of_gram(const Mat& gram) const;
  void rebuild_gram();
  int capacity_;
  int basis_size_;
  ReplaySpec::Selection selection_;
  std::vector<ReplaySample> samples_;
  Mat gram_;  ///< Psi Psi^T, kept for the informative selection
  long stored_ = 0;
  /// informativity()'s buffers, reused: once the stack is full it allocates nothing.
  struct Workspace {
    Mat psi_t, r;
    Eigen::HouseholderQR<Mat> qr;
    Eigen::JacobiSVD<Mat, Eigen::NoQRPreconditioner> svd;
  };
  mutable Workspace workspace_;
};

}  // namespace kairos::agent
