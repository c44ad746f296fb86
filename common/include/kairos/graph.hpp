#pragma once
// The communication graph of the paper (Section II-A).
//
//   A = [a_ij]   a_ij > 0: follower i receives from follower j
//   L = D - A,   D = diag(sum_j a_ij)
//   B0 = diag(b_10, ..., b_N0)   pinning gains from the leader
//   H = L + B0   nonsingular  <=>  the leader is globally reachable
//
// Followers are indexed 0..N-1 here; the paper's follower i is index i-1.
#include <vector>

#include "kairos/linalg.hpp"

namespace kairos {

class Graph {
 public:
  /// Builds the graph; throws std::invalid_argument naming the problem when A
  /// is not square, B0 has the wrong length, an entry is negative or not
  /// finite, or A has a self-loop.
  Graph(Mat adjacency, Vec pinning);

  int size() const { return static_cast<int>(pinning_.size()); }
  const Mat& adjacency() const { return adjacency_; }
  const Vec& pinning() const { return pinning_; }
  double a(int i, int j) const { return adjacency_(i, j); }
  double b(int i) const { return pinning_(i); }

  Mat laplacian() const;
  Mat h_matrix() const;  ///< H = L + B0

  /// kappa_i = b_i0 + sum_j a_ij (eq. kappa_self_G).
  double kappa(int i) const;

  /// N_i = { j : a_ij > 0 }, ascending.
  const std::vector<int>& neighbours(int i) const { return neighbours_[i]; }

  /// The pinned followers { i : b_i0 > 0 }, ascending: the ones that read
  /// the leader's state.
  std::vector<int> pinned() const;

  /// Followers not reachable from the leader through directed edges
  /// (j -> i when a_ij > 0). Empty iff the leader is globally reachable.
  std::vector<int> unreachable_from_leader() const;

  /// The smallest singular value of H: ||e|| <= ||chi|| / sigma_min(H) for
  /// chi = (H (x) I) e, the bound a chi verdict puts on the formation error.
  double sigma_min_h() const;
  /// True when H is nonsingular (checked by its smallest singular value).
  bool leader_globally_reachable() const;

 private:
  Mat adjacency_;
  Vec pinning_;
  std::vector<std::vector<int>> neighbours_;
};

/// chi_i = sum_j a_ij [(x_i - h_i) - (x_j - h_j)] + b_i0 [(x_i - h_i) - x_0].
/// `neighbour_shifted` holds x_j - h_j for j in graph.neighbours(i), in that
/// order; `leader_state` is only read when b_i0 > 0.
SmallVec coordination_error(const Graph& graph, int i, const SmallVec& own_shifted,
                            const std::vector<SmallVec>& neighbour_shifted, const SmallVec& leader_state);

/// chi = (H (x) I_n) e for the stacked formation error e = col(e_1..e_N).
Vec stacked_coordination_error(const Graph& graph, const Vec& stacked_formation_error, int n);

}  // namespace kairos
