// Critic basis, saturated policy and running cost against independent oracles.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "kairos/agent/cost.hpp"
#include "kairos/agent/critic.hpp"
#include "kairos/agent/policy.hpp"
#include "kairos/input_model.hpp"

using namespace kairos;
using namespace kairos::agent;

namespace {

CriticSpec gaussian_spec(CriticSpec::Basis basis) {
  CriticSpec s;
  s.basis = basis;
  s.normalisation = Vec{{5, 5, 3, 3}};
  s.centres = Mat(6, 4);
  s.centres << 4, 0, -6, 0, -4, 0, 6, 0, 2, 3.46, -3, -5.2, -2, -3.46, 3, 5.2, -2, 3.46, 3, -5.2, 2, -3.46, -3, 5.2;
  s.widths = Vec{{8, 7, 6, 9, 8, 5}};
  s.initial_weights = Vec::Ones(6);
  return s;
}

// Central finite differences of the features.
Mat numeric_jacobian(const CriticBasis& b, const Vec& chi) {
  Mat j(b.size(), chi.size());
  for (Eigen::Index c = 0; c < chi.size(); ++c) {
    const double h = 1e-6 * std::max(1.0, std::abs(chi(c)));
    Vec p = chi, m = chi;
    p(c) += h;
    m(c) -= h;
    j.col(c) = (b.features(p) - b.features(m)) / (2 * h);
  }
  return j;
}

}  // namespace

class BasisJacobian : public ::testing::TestWithParam<CriticSpec::Basis> {};

TEST_P(BasisJacobian, MatchesFiniteDifferences) {
  CriticSpec spec = gaussian_spec(GetParam());
  if (GetParam() == CriticSpec::Basis::Quadratic) {
    spec.centres.resize(0, 4);
    spec.initial_weights = Vec::Ones(10);
  }
  if (GetParam() == CriticSpec::Basis::QuadraticBowl) {
    spec.centres.resize(0, 4);
    spec.initial_weights = Vec::Ones(3);
  }
  const CriticBasis basis(spec);
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-30, 30);
  for (int trial = 0; trial < 100; ++trial) {
    Vec chi(4);
    for (int c = 0; c < 4; ++c) chi(c) = u(rng);
    const Mat analytic = basis.jacobian(chi);
    const Mat numeric = numeric_jacobian(basis, chi);
    EXPECT_LT((analytic - numeric).norm(), 1e-6 * (1.0 + analytic.norm())) << "chi = " << chi.transpose();
    // The direct gradient (no Jacobian formed) against the finite differences.
    Vec w(basis.size());
    for (Eigen::Index k = 0; k < w.size(); ++k) w(k) = u(rng) / 10.0;
    const Vec grad_numeric = numeric.transpose() * w;
    EXPECT_LT((Vec(basis.gradient(chi, w)) - grad_numeric).norm(), 1e-6 * (1.0 + grad_numeric.norm())) << "chi = " << chi.transpose();
  }
}

INSTANTIATE_TEST_SUITE_P(AllFamilies, BasisJacobian,
                         ::testing::Values(CriticSpec::Basis::Gaussian, CriticSpec::Basis::GaussianBowl,
                                           CriticSpec::Basis::Quadratic, CriticSpec::Basis::QuadraticBowl));

TEST(CriticBasis, QuadraticWeightsReproduceQuadraticForm) {
  CriticSpec spec;
  spec.basis = CriticSpec::Basis::Quadratic;
  spec.normalisation = Vec{{2, 3}};
  spec.initial_weights = Vec::Ones(3);
  const CriticBasis b(spec);
  Mat p(2, 2);
  p << 1.7, -0.4, -0.4, 2.5;
  const Vec w = b.weights_of_quadratic_form(p);
  const Vec chi{{0.7, -1.9}};
  EXPECT_NEAR(w.dot(b.features(chi)), chi.dot(p * chi), 1e-12);
  EXPECT_LT((b.jacobian(chi).transpose() * w - 2 * p * chi).norm(), 1e-12);
}

TEST(Utility, ClosedFormMatchesQuadrature) {
  // U(u) = 2 ubar r int_0^u atanh(s/ubar) ds, by composite Simpson with 20000 panels.
  const Vec u_bar{{40.0, 3.0}}, r{{0.08, 1.7}};
  for (double frac : {-0.999999, -0.9, -0.5, -1e-3, 0.0, 1e-3, 0.3, 0.75, 0.99, 0.999999}) {
    Vec u = frac * u_bar;
    double quad = 0;
    for (int l = 0; l < 2; ++l) {
      const int n = 20000;
      const double hi = u(l), h = hi / n;
      double acc = 0;
      for (int k = 0; k <= n; ++k) {
        const double s = k * h;
        const double wgt = (k == 0 || k == n) ? 1 : (k % 2 ? 4 : 2);
        acc += wgt * std::atanh(s / u_bar(l));
      }
      quad += 2 * u_bar(l) * r(l) * acc * h / 3;
    }
    // The integrand has a log singularity at |u| = ubar: allow a looser bound there.
    const double tol = std::abs(frac) > 0.9999 ? 1e-3 * (1 + quad) : 1e-8 * (1 + quad);
    EXPECT_NEAR(saturated_utility(u, u_bar, r), quad, tol) << "u/ubar = " << frac;
  }
  EXPECT_EQ(saturated_utility(Vec{{41.0, 0.0}}, u_bar, r), std::numeric_limits<double>::infinity());
  EXPECT_NEAR(saturated_utility(Vec{{40.0, 0.0}}, u_bar, r), 40.0 * 40.0 * 0.08 * 2 * std::log(2.0), 1e-9);
}

TEST(Utility, GradientIsTwoUbarRAtanh) {
  const Vec u_bar{{40.0, 3.0}}, r{{0.08, 1.7}};
  for (double frac : {-0.95, -0.4, 0.0, 0.2, 0.8, 0.97}) {
    const Vec u = frac * u_bar;
    const Vec g = saturated_utility_gradient(u, u_bar, r);
    for (int l = 0; l < 2; ++l) {
      EXPECT_NEAR(g(l), 2 * u_bar(l) * r(l) * std::atanh(u(l) / u_bar(l)), 1e-12 * (1 + std::abs(g(l))));
      const double h = 1e-6 * u_bar(l);
      Vec p = u, m = u;
      p(l) += h;
      m(l) -= h;
      const double fd = (saturated_utility(p, u_bar, r) - saturated_utility(m, u_bar, r)) / (2 * h);
      EXPECT_NEAR(g(l), fd, 1e-5 * (1 + std::abs(g(l))));
    }
  }
}

TEST(Policy, StaysStrictlyInsideTheBoundForHugeGradients) {
  const Mat g = velocity_channel_matrix(Vec{{3.4, 2.0}});
  for (double ub : {1e-6, 0.5, 40.0, 1e6}) {
    const Vec u_bar{{ub, ub}}, r{{0.08, 0.08}};
    for (double mag : {1.0, 1e3, 1e10, 1e100, 1e300}) {
      for (double sign : {-1.0, 1.0}) {
        const Vec grad{{0, 0, sign * mag, -sign * mag}};
        const Vec u = saturated_policy(u_bar, r, g, grad);
        ASSERT_TRUE(u.allFinite());
        for (int l = 0; l < 2; ++l) EXPECT_LT(std::abs(u(l)), u_bar(l)) << "ubar " << ub << " |grad| " << mag;
      }
    }
  }
}

TEST(Policy, MatchesTheClosedFormAwayFromSaturationAndOpposesTheGradient) {
  const Vec u_bar{{40, 40}}, r{{0.08, 0.08}};
  const Mat g = velocity_channel_matrix(Vec{{2.0, 1.5}});
  const Vec grad{{1, -2, 0.3, -0.1}};
  const Vec u = saturated_policy(u_bar, r, g, grad);
  for (int l = 0; l < 2; ++l) {
    const double z = 0.5 / (r(l) * u_bar(l)) * (g.col(l).dot(grad));
    EXPECT_NEAR(u(l), -u_bar(l) * std::tanh(z), 1e-12);
  }
  EXPECT_LT(u.dot(g.transpose() * grad), 0.0);
}

TEST(Policy, AdversaryEstimateIsTheStationaryPoint) {
  // varpi = 1/(2 gamma^2) T^-1 B^T grad maximises grad^T B varpi - gamma^2 varpi^T T varpi.
  const double gamma = 1.7;
  const Vec t{{1.0, 2.0, 0.5, 3.0}};
  Mat b = Mat::Zero(4, 4);
  b.block(2, 0, 2, 2) = Mat::Identity(2, 2) * 2.0;
  b.block(2, 2, 2, 2) = Mat::Identity(2, 2) * 1.3;
  const Vec grad{{0.4, -1.0, 2.0, -0.7}};
  const Vec w = adversary_estimate(gamma, t, b, grad);
  auto h = [&](const Vec& v) { return grad.dot(b * v) - gamma * gamma * v.cwiseAbs2().dot(t); };
  for (int c = 0; c < 4; ++c) {
    Vec p = w;
    p(c) += 1e-3;
    Vec m = w;
    m(c) -= 1e-3;
    EXPECT_LT(h(p), h(w));
    EXPECT_LT(h(m), h(w));
  }
}

TEST(Policy, AdversaryCostEqualsTheMatrixFormWithoutTheMatrix) {
  // gamma^2 varpi^T T varpi with varpi from the matrix form, B = s [D G] on the velocity rows.
  const double gamma = 1.7;
  const Vec t{{1.0, 2.0, 0.5, 3.0}};
  const Vec d{{0.9, 1.1}}, g{{2.0, 1.3}};
  const Vec grad{{0.4, -1.0, 2.0, -0.7}};
  for (const double scale : {1.0, -0.6}) {
    SmallMat b(4, 4);
    b << velocity_channel_matrix(scale * SmallVec(d)), velocity_channel_matrix(scale * SmallVec(g));
    const Vec w = adversary_estimate(gamma, t, b, grad);
    EXPECT_NEAR(adversary_cost(gamma, t, scale, d, g, grad), gamma * gamma * w.cwiseAbs2().dot(t), 1e-12) << scale;
    // Each channel counts: a changed D entry or gradient entry moves it.
    EXPECT_NE(adversary_cost(gamma, t, scale, Vec{{0.9, 1.2}}, g, grad), adversary_cost(gamma, t, scale, d, g, grad));
    EXPECT_NE(adversary_cost(gamma, t, scale, d, g, Vec{{0.4, -1.0, 2.0, -0.8}}), adversary_cost(gamma, t, scale, d, g, grad));
  }
}

TEST(StatePenalty, TwoPowerTerms) {
  StatePenalty q{Vec{{1, 2, 3, 4}}, 11.3, 0.7, 1.9, 0.65, 1.35};
  const Vec chi{{1, -2, 0.5, 3}};
  const double n = chi.norm();
  EXPECT_NEAR(q(chi), 1 + 8 + 0.75 + 36 + 11.3 * (0.7 * std::pow(n, 1.3) + 1.9 * std::pow(n, 2.7)), 1e-9);
  EXPECT_EQ(q(Vec::Zero(4)), 0.0);
}
