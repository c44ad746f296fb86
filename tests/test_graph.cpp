// Graph quantities (Section II-A) and chi_i (the coordination error).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kairos/graph.hpp"

using kairos::Graph;
using kairos::Mat;
using kairos::Vec;

namespace {

Graph paper_graph() {
  Mat a(4, 4);
  a << 0, 1, 0, 1, 1, 0, 1, 0, 0, 1, 0, 1, 1, 0, 1, 0;
  return Graph(a, Vec{{1.4, 0, 0, 1.2}});
}

}  // namespace

TEST(Graph, PaperCycleMatrices) {
  const Graph g = paper_graph();
  Mat h(4, 4);
  h << 3.4, -1, 0, -1, -1, 2, -1, 0, 0, -1, 2, -1, -1, 0, -1, 3.2;
  EXPECT_TRUE(g.h_matrix().isApprox(h));
  EXPECT_DOUBLE_EQ(g.kappa(0), 3.4);
  EXPECT_DOUBLE_EQ(g.kappa(1), 2.0);
  EXPECT_DOUBLE_EQ(g.kappa(3), 3.2);
  EXPECT_EQ(g.neighbours(0), (std::vector<int>{1, 3}));
  EXPECT_TRUE(g.leader_globally_reachable());
  EXPECT_TRUE(g.unreachable_from_leader().empty());
}

TEST(Graph, ThePinnedFollowersAreThoseWithAPinningGain) {
  EXPECT_EQ(paper_graph().pinned(), (std::vector<int>{0, 3}));
  const Graph one(Mat::Zero(3, 3), Vec{{0, 0.5, 0}});
  EXPECT_EQ(one.pinned(), (std::vector<int>{1}));
}

TEST(Graph, UnreachableLeaderIsDetected) {
  // Follower 3 listens only to follower 4 and 4 only to 3: no path from the leader.
  Mat a = Mat::Zero(4, 4);
  a(1, 0) = 1;  // 2 <- 1
  a(2, 3) = 1;  // 3 <- 4
  a(3, 2) = 1;  // 4 <- 3
  const Graph g(a, Vec{{1.0, 0, 0, 0}});
  EXPECT_FALSE(g.leader_globally_reachable());
  EXPECT_EQ(g.unreachable_from_leader(), (std::vector<int>{2, 3}));
  // No pinning at all.
  EXPECT_FALSE(Graph(paper_graph().adjacency(), Vec::Zero(4)).leader_globally_reachable());
}

TEST(Graph, RejectsSelfLoopsAndNegativeWeights) {
  Mat a = Mat::Zero(2, 2);
  a(0, 0) = 1;
  EXPECT_THROW(Graph(a, Vec::Ones(2)), std::invalid_argument);
  a(0, 0) = 0;
  a(0, 1) = -1;
  EXPECT_THROW(Graph(a, Vec::Ones(2)), std::invalid_argument);
  EXPECT_THROW(Graph(Mat::Zero(2, 2), Vec::Ones(3)), std::invalid_argument);
}

// chi = (H (x) I_n) e on random directed weighted graphs, agent by agent.
TEST(Graph, LocalChiEqualsStackedKroneckerForm) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-5, 5), w(0.1, 2.0), coin(0, 1);
  const int n = 4;
  for (int trial = 0; trial < 200; ++trial) {
    const int N = 2 + trial % 7;
    Mat a = Mat::Zero(N, N);
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j)
        if (i != j && coin(rng) < 0.4) a(i, j) = w(rng);
    Vec b = Vec::Zero(N);
    b(trial % N) = w(rng);
    if (coin(rng) < 0.5) b((trial + 1) % N) = w(rng);
    const Graph g(a, b);
    Vec x0(n), e(N * n);
    for (int c = 0; c < n; ++c) x0(c) = u(rng);
    std::vector<Vec> x(N), h(N);
    for (int i = 0; i < N; ++i) {
      x[i] = Vec(n);
      h[i] = Vec(n);
      for (int c = 0; c < n; ++c) {
        x[i](c) = u(rng);
        h[i](c) = u(rng);
      }
      e.segment(i * n, n) = x[i] - x0 - h[i];
    }
    const Vec chi = kairos::stacked_coordination_error(g, e, n);
    for (int i = 0; i < N; ++i) {
      std::vector<kairos::SmallVec> nb;
      for (int j : g.neighbours(i)) nb.push_back(x[j] - h[j]);
      const Vec local = kairos::coordination_error(g, i, x[i] - h[i], nb, x0);
      EXPECT_LT((local - chi.segment(i * n, n)).norm(), 1e-12 * (1 + chi.norm())) << "trial " << trial << " i " << i;
    }
  }
}

TEST(Graph, CoordinationErrorChecksNeighbourCount) {
  const Graph g = paper_graph();
  EXPECT_THROW(kairos::coordination_error(g, 0, kairos::SmallVec::Zero(4), {kairos::SmallVec::Zero(4)}, kairos::SmallVec::Zero(4)), std::invalid_argument);
}

// ||e|| <= ||chi|| / sigma_min(H): closed forms of sigma_min(H).
TEST(Graph, SmallestSingularValueOfH) {
  Mat one(1, 1);
  one << 0;
  EXPECT_DOUBLE_EQ(Graph(one, Vec{{2.0}}).sigma_min_h(), 2.0);  // H = [2]
  Mat chain(2, 2);  // 2 follows 1, 1 is pinned: H = [[1, 0], [-1, 1]]
  chain << 0, 0, 1, 0;
  EXPECT_NEAR(Graph(chain, Vec{{1.0, 0.0}}).sigma_min_h(), std::sqrt((3.0 - std::sqrt(5.0)) / 2.0), 1e-12);  // 1/golden ratio
  // The paper's cycle: the eigenvalues of the symmetric H = L + B0 are its singular values.
  const Graph g = paper_graph();
  Eigen::SelfAdjointEigenSolver<Mat> eig(g.h_matrix());
  EXPECT_NEAR(g.sigma_min_h(), eig.eigenvalues().cwiseAbs().minCoeff(), 1e-12);
}
