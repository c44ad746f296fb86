#include "kairos/graph.hpp"

#include <cmath>
#include <queue>
#include <stdexcept>

namespace kairos {

Graph::Graph(Mat adjacency, Vec pinning) : adjacency_(std::move(adjacency)), pinning_(std::move(pinning)) {
  const auto n = pinning_.size();
  if (adjacency_.rows() != adjacency_.cols())
    throw std::invalid_argument("adjacency must be square, got " + std::to_string(adjacency_.rows()) + "x" +
                                std::to_string(adjacency_.cols()));
  if (adjacency_.rows() != n)
    throw std::invalid_argument("pinning has " + std::to_string(n) + " entries but adjacency is " +
                                std::to_string(adjacency_.rows()) + "x" + std::to_string(adjacency_.cols()));
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(pinning_(i)) || pinning_(i) < 0)
      throw std::invalid_argument("pinning[" + std::to_string(i) + "] must be finite and >= 0");
    for (Eigen::Index j = 0; j < n; ++j) {
      const double v = adjacency_(i, j);
      if (!std::isfinite(v) || v < 0)
        throw std::invalid_argument("adjacency[" + std::to_string(i) + "][" + std::to_string(j) +
                                    "] must be finite and >= 0");
    }
    if (adjacency_(i, i) != 0.0)
      throw std::invalid_argument("adjacency[" + std::to_string(i) + "][" + std::to_string(i) +
                                  "] is a self-loop; the diagonal must be 0");
  }
  neighbours_.resize(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j)
      if (adjacency_(i, j) > 0) neighbours_[static_cast<std::size_t>(i)].push_back(static_cast<int>(j));
}

Mat Graph::laplacian() const {
  Mat l = -adjacency_;
  for (int i = 0; i < size(); ++i) l(i, i) = adjacency_.row(i).sum();
  return l;
}

Mat Graph::h_matrix() const {
  Mat h = laplacian();
  h.diagonal() += pinning_;
  return h;
}

double Graph::kappa(int i) const { return pinning_(i) + adjacency_.row(i).sum(); }

std::vector<int> Graph::pinned() const {
  std::vector<int> out;
  for (int i = 0; i < size(); ++i)
    if (pinning_(i) > 0) out.push_back(i);
  return out;
}

std::vector<int> Graph::unreachable_from_leader() const {
  const int n = size();
  std::vector<bool> seen(static_cast<std::size_t>(n), false);
  std::queue<int> frontier;
  for (int i = 0; i < n; ++i)
    if (pinning_(i) > 0) {
      seen[static_cast<std::size_t>(i)] = true;
      frontier.push(i);
    }
  // Information flows j -> i when a_ij > 0.
  while (!frontier.empty()) {
    const int j = frontier.front();
    frontier.pop();
    for (int i = 0; i < n; ++i)
      if (!seen[static_cast<std::size_t>(i)] && adjacency_(i, j) > 0) {
        seen[static_cast<std::size_t>(i)] = true;
        frontier.push(i);
      }
  }
  std::vector<int> out;
  for (int i = 0; i < n; ++i)
    if (!seen[static_cast<std::size_t>(i)]) out.push_back(i);
  return out;
}

double Graph::sigma_min_h() const {
  if (size() == 0) return 0.0;
  Eigen::JacobiSVD<Mat> svd(h_matrix());
  return svd.singularValues()(svd.singularValues().size() - 1);
}

bool Graph::leader_globally_reachable() const {
  if (size() == 0) return false;
  const Mat h = h_matrix();
  Eigen::JacobiSVD<Mat> svd(h);
  const double smax = svd.singularValues()(0);
  const double smin = svd.singularValues()(svd.singularValues().size() - 1);
  return smin > 1e-12 * std::max(1.0, smax) && unreachable_from_leader().empty();
}

SmallVec coordination_error(const Graph& graph, int i, const SmallVec& own_shifted,
                            const std::vector<SmallVec>& neighbour_shifted, const SmallVec& leader_state) {
  const auto& nb = graph.neighbours(i);
  if (neighbour_shifted.size() != nb.size())
    throw std::invalid_argument("coordination_error: follower " + std::to_string(i + 1) + " expects " +
                                std::to_string(nb.size()) + " neighbour states, got " +
                                std::to_string(neighbour_shifted.size()));
  SmallVec chi = SmallVec::Zero(own_shifted.size());
  for (std::size_t k = 0; k < nb.size(); ++k) chi += graph.a(i, nb[k]) * (own_shifted - neighbour_shifted[k]);
  if (graph.b(i) > 0) chi += graph.b(i) * (own_shifted - leader_state);
  return chi;
}

Vec stacked_coordination_error(const Graph& graph, const Vec& e, int n) {
  const int N = graph.size();
  Vec chi = Vec::Zero(e.size());
  const Mat h = graph.h_matrix();
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j)
      if (h(i, j) != 0.0) chi.segment(i * n, n) += h(i, j) * e.segment(j * n, n);
  return chi;
}

}  // namespace kairos
