#include "kairos/agent/replay_stack.hpp"

#include <stdexcept>

#include <cmath>

namespace kairos::agent {
namespace {
Vec psi_of(const Vec& dphi) { return dphi / regressor_norm(dphi); }
}  // namespace

ReplayStack::ReplayStack(int capacity, int basis_size, ReplaySpec::Selection selection)
    : capacity_(capacity), basis_size_(basis_size), selection_(selection), gram_(Mat::Zero(basis_size, basis_size)) {
  samples_.reserve(static_cast<std::size_t>(capacity));
}

double ReplayStack::sigma_min_of_gram(const Mat& gram) const {
  if (size() < basis_size_) return 0.0;
  Eigen::SelfAdjointEigenSolver<Mat> es(gram, Eigen::EigenvaluesOnly);
  return std::sqrt(std::max(0.0, es.eigenvalues()(0)));
}

bool ReplayStack::offer(ReplaySample sample) {
  const Vec psi = psi_of(sample.delta_phi);
  if (size() < capacity_) {
    gram_ += psi * psi.transpose();
    samples_.push_back(std::move(sample));
    ++stored_;
      return true;
  }
  switch (selection_) {
    case ReplaySpec::Selection::First:
      return false;
    case ReplaySpec::Selection::Fifo: {
      samples_.erase(samples_.begin());
      samples_.push_back(std::move(sample));
      rebuild_gram();
      ++stored_;
      return true;
    }
    case ReplaySpec::Selection::Informative: {
      const double current = sigma_min_of_gram(gram_);
      double best = current;
      int best_k = -1;
      for (int k = 0; k < size(); ++k) {
        const Vec old = psi_of(samples_[static_cast<std::size_t>(k)].delta_phi);
        const Mat g = gram_ - old * old.transpose() + psi * psi.transpose();
        const double s = sigma_min_of_gram(g);
        if (s > best) {
          best = s;
          best_k = k;
        }
      }
      if (best_k < 0) return false;
      samples_[static_cast<std::size_t>(best_k)] = std::move(sample);
      rebuild_gram();
      ++stored_;
      return true;
    }
  }
  return false;
}

void ReplayStack::restore(std::vector<ReplaySample> samples) {
  if (static_cast<int>(samples.size()) > capacity_) throw std::invalid_argument("replay stack: more samples than the capacity");
  for (const auto& smp : samples)
    if (smp.delta_phi.size() != basis_size_) throw std::invalid_argument("replay stack: a sample of another basis size");
  samples_ = std::move(samples);
  rebuild_gram();
}

void ReplayStack::rebuild_gram() {
  // Rebuilt rather than downdated, so that no round-off accumulates.
  gram_.setZero();
  for (const auto& s : samples_) {
    const Vec p = psi_of(s.delta_phi);
    gram_ += p * p.transpose();
  }
}

// sigma_min(Psi) as the smallest singular value of R in Psi^T = Q R (M x K,
// Householder): the same singular values, with one small K x K SVD instead of
// Jacobi sweeps preconditioned by a pivoting QR of the wide matrix. Both are
// backward stable (absolute error ~ eps sigma_max): a Gram-matrix eigenvalue
// would not be, and the threshold it is compared with can be 1e-9.
double ReplayStack::informativity() const {
  if (size() < basis_size_) return 0.0;
  // The workspace keeps its storage: once the stack is full nothing is allocated.
  auto& w = workspace_;
  w.psi_t.resize(size(), basis_size_);
  for (int k = 0; k < size(); ++k) {
    const Vec& d = samples_[static_cast<std::size_t>(k)].delta_phi;
    w.psi_t.row(k) = d.transpose() / regressor_norm(d);
  }
  w.qr.compute(w.psi_t);
  w.r = w.qr.matrixQR().topRows(basis_size_).triangularView<Eigen::Upper>();
  w.svd.compute(w.r);
  return w.svd.singularValues()(basis_size_ - 1);
}

}  // namespace kairos::agent
