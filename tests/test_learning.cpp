// Bellman window, replay stack and the two-power critic update, with a
// linear-quadratic oracle (the Riccati solution of a double integrator).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/SVD>

#include "kairos/agent/bellman.hpp"
#include "kairos/agent/critic.hpp"
#include "kairos/agent/critic_update.hpp"
#include "kairos/agent/follower.hpp"
#include "kairos/agent/policy.hpp"
#include "kairos/cost.hpp"
#include "kairos/deadline.hpp"
#include "kairos/agent/replay_stack.hpp"
#include "kairos/input_model.hpp"
#include "kairos/rk4.hpp"
#include "kairos/scenario.hpp"
#include "support/synthetic_inputs.hpp"

using namespace kairos;
using namespace kairos::agent;

TEST(BellmanWindow, TrapezoidAndDeltaPhiOverTheWindow) {
  const double dt = 0.01;
  BellmanWindow w(25, 1, dt);
  for (int k = 0; k <= 60; ++k) {
    const double t = k * dt;
    w.push(Vec::Constant(1, t * t), std::cos(t));
    if (k < 25) {
      EXPECT_FALSE(w.full());
      continue;
    }
    ASSERT_TRUE(w.full());
    const double t0 = t - 0.25;
    EXPECT_NEAR(w.delta_phi()(0), t * t - t0 * t0, 1e-12);
    // int cos = sin t - sin t0, trapezoid error <= T h^2 max|cos''| / 12
    EXPECT_NEAR(w.integral(), std::sin(t) - std::sin(t0), 0.25 * dt * dt / 12 + 1e-12);
  }
}

TEST(ReplayStack, InformativityIsTheSmallestSingularValueOfPsi) {
  ReplayStack st(10, 3, ReplaySpec::Selection::Fifo);
  EXPECT_EQ(st.informativity(), 0.0);
  st.offer({Vec{{1, 0, 0}}, 0, 0});
  st.offer({Vec{{0, 1, 0}}, 0, 0});
  EXPECT_EQ(st.informativity(), 0.0);  // fewer samples than basis functions
  st.offer({Vec{{0, 0, 2}}, 0, 0});
  // psi = dphi / (1 + |dphi|^2): (0.5, 0.5, 0.4) on the diagonal
  EXPECT_NEAR(st.informativity(), 0.4, 1e-12);
}

TEST(ReplayStack, InformativityEqualsTheSvdOfPsi) {
  // The oracle: the smallest singular value of the wide Psi = [psi_1 ... psi_M]
  // by Jacobi SVD, on well and badly conditioned stacks (sigma_min down to
  // ~1e-12, where a Gram-matrix eigenvalue would be off by ~1e-9), under every selection rule.
  std::mt19937 rng(5);
  std::normal_distribution<double> normal;
  for (const auto selection : {ReplaySpec::Selection::Fifo, ReplaySpec::Selection::Informative, ReplaySpec::Selection::First}) {
    for (const double spread : {1.0, 1e-3, 1e-11}) {
      ReplayStack st(12, 4, selection);
      for (int k = 0; k < 30; ++k) {
        Vec d(4);
        for (int c = 0; c < 4; ++c) d(c) = normal(rng) * (c == 3 ? spread : 1.0);
        st.offer({d, 0, double(k)});
        if (st.size() < 4) continue;
        Mat psi(4, st.size());
        for (int j = 0; j < st.size(); ++j) {
          const Vec& dp = st.samples()[static_cast<std::size_t>(j)].delta_phi;
          psi.col(j) = dp / regressor_norm(dp);
        }
        const double svd = Eigen::JacobiSVD<Mat>(psi).singularValues()(3);
        EXPECT_NEAR(st.informativity(), svd, 1e-14) << "sample " << k << " spread " << spread;
      }
    }
  }
}

TEST(ReplayStack, SelectionRules) {
  auto fill = [](ReplayStack& st) {
    for (int k = 0; k < 3; ++k) st.offer({Vec{{1.0, 1.0 + 1e-3 * k}}, double(k), double(k)});
  };
  ReplayStack fifo(3, 2, ReplaySpec::Selection::Fifo), first(3, 2, ReplaySpec::Selection::First),
      info(3, 2, ReplaySpec::Selection::Informative);
  fill(fifo);
  fill(first);
  fill(info);
  const ReplaySample orthogonal{Vec{{1.0, -1.0}}, 9, 9};
  EXPECT_TRUE(fifo.offer(orthogonal));
  EXPECT_EQ(fifo.samples().front().time, 1.0);
  EXPECT_FALSE(first.offer(orthogonal));
  const double before = info.informativity();
  EXPECT_TRUE(info.offer(orthogonal));
  EXPECT_GT(info.informativity(), 10 * before);
  // A sample that adds nothing is refused by the informative rule.
  EXPECT_FALSE(info.offer({Vec{{1.0, 1.0}}, 10, 10}));
}

namespace {

// Double integrator x1' = x2, x2' = u, cost x^T x + u^2: the Riccati solution
// is P = [[sqrt3, 1], [1, sqrt3]], u* = -[1, sqrt3] x, V* = x^T P x.
struct LqData {
  CriticBasis basis;
  Vec w_star;
  std::vector<ReplaySample> samples;
};

LqData lq_samples(int count, unsigned seed) {
  CriticSpec spec;
  spec.basis = CriticSpec::Basis::Quadratic;
  spec.normalisation = Vec::Ones(2);
  spec.initial_weights = Vec::Zero(3);
  LqData d{CriticBasis(spec), Vec(), {}};
  const double s3 = std::sqrt(3.0);
  Mat p(2, 2);
  p << s3, 1, 1, s3;
  d.w_star = d.basis.weights_of_quadratic_form(p);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-2, 2);
  const double dt = 1e-3, window = 0.25;
  const int steps = static_cast<int>(window / dt);
  auto f = [&](double, const Vec& x) { return Vec{{x(1), -(x(0) + s3 * x(1))}}; };
  auto cost = [&](const Vec& x) {
    const double uu = -(x(0) + s3 * x(1));
    return x.squaredNorm() + uu * uu;
  };
  for (int k = 0; k < count; ++k) {
    Vec x{{u(rng), u(rng)}};
    const Vec phi0 = d.basis.features(x);
    double rho = 0.5 * cost(x);
    for (int s = 0; s < steps; ++s) {
      x = rk4_step(f, 0.0, x, dt);
      rho += (s + 1 == steps ? 0.5 : 1.0) * cost(x);
    }
    d.samples.push_back({d.basis.features(x) - phi0, rho * dt, double(k)});
  }
  return d;
}

}  // namespace

TEST(CriticUpdate, TheRiccatiWeightsZeroTheResidual) {
  const auto d = lq_samples(20, 1);
  // Exact up to the trapezoid rule on the 1 ms grid: |error| <= T h^2 max|r''| / 12 ~ 1e-5.
  double worst = 0;
  for (const auto& s : d.samples) {
    EXPECT_NEAR(bellman_residual(d.w_star, s.delta_phi, s.rho), 0.0, 1e-5 * (1 + std::abs(s.rho)));
    worst = std::max(worst, std::abs(bellman_residual(d.w_star, s.delta_phi, s.rho)));
  }
  // ... while other weights leave residuals orders of magnitude larger.
  double other = 0;
  for (const auto& s : d.samples) other = std::max(other, std::abs(bellman_residual(1.1 * d.w_star, s.delta_phi, s.rho)));
  EXPECT_GT(other, 100 * worst);
}

TEST(CriticUpdate, ProximalTwoPowerFlowRecoversTheRiccatiWeights) {
  const auto d = lq_samples(30, 2);
  ResidualObjective obj(TwoPowerExponents(0.65, 1.70));
  for (const auto& s : d.samples) obj.add(s.delta_phi, s.rho, 1.2, 0.18);
  Vec w = Vec::Constant(3, 50.0);  // far from W* = (1.73, 2, 1.73)
  double prev = obj.value(w);
  for (int k = 0; k < 400; ++k) {
    w = proximal_update(obj, w, 10.0 * 0.01, 12);
    const double now = obj.value(w);
    EXPECT_LE(now, prev * (1 + 1e-12));  // the proximal step never raises E
    prev = now;
  }
  EXPECT_LT((w - d.w_star).norm(), 1e-3 * d.w_star.norm()) << "W = " << w.transpose();
}

TEST(CriticUpdate, ProximalIsStableWhereEulerOverflows) {
  const auto d = lq_samples(30, 3);
  ResidualObjective obj(TwoPowerExponents(0.65, 1.70));
  for (const auto& s : d.samples) obj.add(s.delta_phi, s.rho, 1.2, 0.18);
  const double huge_step = 1e7 * 0.01;
  Vec we = Vec::Constant(3, 50.0), wp = we;
  for (int k = 0; k < 30; ++k) {
    we = euler_update(obj, we, huge_step);
    wp = proximal_update(obj, wp, huge_step, 30);
  }
  EXPECT_FALSE(we.allFinite() && (we - d.w_star).norm() < 1.0);  // explicit Euler blows up
  EXPECT_TRUE(wp.allFinite());
  EXPECT_LT((wp - d.w_star).norm(), 1e-3 * d.w_star.norm());
}

TEST(CriticUpdate, GradientIsTheTwoPowerLawOfTheUpdate) {
  // grad E = sum psi_k [k1 |delta|^g1 sgn + k2 |delta|^g2 sgn] (eq. irl_objective_gradient_basic),
  // checked against finite differences of E.
  const auto d = lq_samples(8, 4);
  ResidualObjective obj(TwoPowerExponents(0.65, 1.70));
  for (const auto& s : d.samples) obj.add(s.delta_phi, s.rho, 1.2, 0.18);
  const Vec w{{3.0, -1.0, 0.5}};
  const Vec g = obj.gradient(w);
  for (int c = 0; c < 3; ++c) {
    Vec p = w, m = w;
    p(c) += 1e-6;
    m(c) -= 1e-6;
    EXPECT_NEAR(g(c), (obj.value(p) - obj.value(m)) / 2e-6, 1e-5 * (1 + g.norm()));
  }
}

TEST(CriticUpdate, ValueGradientAndHessianAgreeWithTheClosedFormAndFiniteDifferences) {
  // E, grad E and the Hessian from the residual powers kept by value(W, at),
  // against E and grad E written out with std::pow here, and the Hessian
  // against central differences of that gradient. Every residual here is
  // above the Hessian's floor; the test below covers the ones beneath it.
  const auto d = lq_samples(8, 6);
  const TwoPowerExponents e(0.65, 1.70);
  ResidualObjective obj(e);
  for (const auto& s : d.samples) obj.add(s.delta_phi, s.rho, 1.2, 0.18);
  const Vec w{{3.0, -1.0, 0.5}};
  auto closed_form = [&](const Vec& x, Vec* grad) {
    double v = 0;
    if (grad) grad->setZero(x.size());
    for (const auto& s : d.samples) {
      const double r = bellman_residual(x, s.delta_phi, s.rho), a = std::abs(r), mu = 1.0 + s.delta_phi.squaredNorm();
      v += (1.2 * std::pow(a, e.gamma1 + 1) / (e.gamma1 + 1) + 0.18 * std::pow(a, e.gamma2 + 1) / (e.gamma2 + 1)) / mu;
      if (grad) *grad += ((r > 0) - (r < 0)) * (1.2 * std::pow(a, e.gamma1) + 0.18 * std::pow(a, e.gamma2)) / mu * s.delta_phi;
    }
    return v;
  };
  ResidualPowers at;
  Vec g, g_closed;
  Mat h;
  const double v = obj.value(w, at);
  EXPECT_NEAR(v, closed_form(w, &g_closed), 1e-12 * v);
  obj.gradient(at, g);
  EXPECT_LT((g - g_closed).norm(), 1e-12 * g_closed.norm());
  obj.hessian(at, h);
  EXPECT_LT((h - h.transpose()).norm(), 1e-14 * h.norm());
  for (int c = 0; c < 3; ++c) {
    Vec p = w, m = w, gp, gm;
    p(c) += 1e-6;
    m(c) -= 1e-6;
    closed_form(p, &gp);
    closed_form(m, &gm);
    EXPECT_LT((h.col(c) - (gp - gm) / 2e-6).norm(), 1e-5 * (1 + h.norm())) << "column " << c;
  }
  // The overloads that take W give the same (they fill their own powers).
  EXPECT_EQ(obj.value(w), v);
  EXPECT_EQ(obj.gradient(w), g);
  Mat h_w;
  obj.hessian(w, h_w);
  EXPECT_EQ(h_w, h);
}

TEST(CriticUpdate, HessianTakesTheFloorsPowerForResidualsBelowTheFloor) {
  // |delta|^(g-1) is unbounded at delta = 0 for g < 1: below the floor the
  // Hessian's weight is floor^(g-1), written out here with std::pow. Three
  // terms on orthogonal regressors so that each one's weight is a diagonal
  // entry: a residual of exactly 0, one of 1e-12 and one of 0.5 (above).
  const TwoPowerExponents e(0.65, 1.70);
  ResidualObjective obj(e);
  const Vec w{{2.0, -1.0, 0.5}};
  const double floor = 1e-9, k1 = 1.2, k2 = 0.18;
  const double residuals[] = {0.0, 1e-12, 0.5};
  for (int q = 0; q < 3; ++q) {
    Vec dphi = Vec::Zero(3);
    dphi(q) = 2.0;
    obj.add(dphi, residuals[q] - w.dot(dphi), k1, k2);  // delta = W^T dphi + rho
  }
  ResidualPowers at;
  obj.value(w, at);
  Mat h;
  obj.hessian(at, h, floor);
  auto weight = [&](double a) {  // (k1 g1 a^(g1-1) + k2 g2 a^(g2-1)) / mu * dphi_q^2
    return (k1 * e.gamma1 * std::pow(a, e.gamma1 - 1) + k2 * e.gamma2 * std::pow(a, e.gamma2 - 1)) / (1.0 + 4.0) * 4.0;
  };
  EXPECT_NEAR(h(0, 0), weight(floor), 1e-12 * weight(floor));
  EXPECT_NEAR(h(1, 1), weight(floor), 1e-12 * weight(floor));
  EXPECT_NEAR(h(2, 2), weight(0.5), 1e-12 * weight(0.5));
  EXPECT_EQ(h(0, 1), 0.0);
  EXPECT_TRUE(h.allFinite());
}

TEST(CriticUpdate, ProximalUpdateSolvesItsOptimalityCondition) {
  // V = argmin E(V) + ||V - W||^2 / (2h)  <=>  grad E(V) + (V - W) / h = 0:
  // the Newton iterations must drive that residual to round-off, which they
  // do only with the gradient and Hessian of each new iterate.
  const auto d = lq_samples(12, 7);
  ResidualObjective obj(TwoPowerExponents(0.65, 1.70));
  for (const auto& s : d.samples) obj.add(s.delta_phi, s.rho, 1.2, 0.18);
  const Vec w = Vec::Constant(3, 20.0);
  for (const double h : {0.01, 1.0, 100.0}) {
    const Vec v = proximal_update(obj, w, h, 30);
    const Vec optimality = obj.gradient(v) + (v - w) / h;
    EXPECT_LT(optimality.norm(), 1e-8 * (1.0 + obj.gradient(w).norm())) << "h = " << h << ", V = " << v.transpose();
  }
}

// A diverged critic (weights near 1e200: E and its gradient overflow) gets
// no step: no candidate along a non-finite direction can be accepted, and
// the update returns its starting weights as they were, finite or not.
TEST(CriticUpdate, ProximalUpdateOfAnOverflowingObjectiveKeepsTheWeights) {
  const auto d = lq_samples(12, 7);
  ResidualObjective obj(TwoPowerExponents(0.65, 1.70));
  for (const auto& s : d.samples) obj.add(s.delta_phi, s.rho, 1.2, 0.18);
  const Vec w = Vec::Constant(3, 1e200);
  ASSERT_FALSE(std::isfinite(obj.value(w)));
  const Vec v = proximal_update(obj, w, 0.01, 30);
  EXPECT_EQ(v, w);
  // And a finite start next to it still moves (the early stop is not taken).
  const Vec w_finite = Vec::Constant(3, 20.0);
  EXPECT_NE(proximal_update(obj, w_finite, 0.01, 30), w_finite);
}

// Theorem 2 (i): with exact residuals and alpha_c from eq. alpha_ci_exact,
// the replay-driven critic error vanishes within T_W.
TEST(CriticUpdate, ExactDesignGainConvergesWithinTheCriticHorizon) {
  const auto d = lq_samples(20, 5);
  ReplayStack st(20, 3, ReplaySpec::Selection::Fifo);
  for (const auto& s : d.samples) st.offer(s);
  const double sigma = st.informativity();
  ASSERT_GT(sigma, 0.0);
  Scenario sc;
  sc.followers.resize(1);
  auto design = design_deadline(sc);
  design.t_w = 2.0;
  const double alpha = critic_gain(design, sc.learning, sigma, st.size()).alpha_exact;
  ResidualObjective obj(design.exponents);
  for (const auto& s : st.samples()) obj.add(s.delta_phi, s.rho, sc.learning.k1_replay, sc.learning.k2_replay);
  Vec w = d.w_star + Vec{{20.0, -15.0, 30.0}};
  const double dt = 1e-3;
  for (int k = 0; k * dt < design.t_w; ++k) w = proximal_update(obj, w, alpha * dt, 20);
  // The residuals are exact up to the trapezoid and RK4 errors (~1e-7).
  EXPECT_LT((w - d.w_star).norm(), 1e-3) << "alpha = " << alpha << ", W = " << w.transpose();
}

// The residual a learning follower reports is the integral Bellman residual
// delta(k) = W_k . (phi(chi(k)) - phi(chi(k - T))) + rho(k) of its own running
// cost, recomputed here from the paper's terms at every step of the window:
// r_hat = Q(chi) + U(u_i) - gamma^2 |varpi_i|^2 + sum_j (U_j(u_j) - gamma^2 |varpi_j|^2),
// rho by the trapezoid over T. A learning step that left the cost out (or
// the fixed critic's shortcut taken while learning) fails it.
TEST(Follower, ReportsTheIntegralBellmanResidualOfItsRunningCost) {
  const Scenario s = load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper.yaml", kairos::testing::keep_learning());
  const DeadlineDesign design = design_deadline(s);
  FollowerController c(s, 0, design);
  const CriticBasis basis(s.critic);
  const StatePenalty penalty = state_penalty(s, design.lambda_x);
  const double dt = s.time.dt, gamma = s.cost.attenuation, kappa = s.graph.kappa(0);
  const auto window = static_cast<int>(std::llround(s.learning.window / dt));
  const auto& ids = s.graph.neighbours(0);
  std::vector<double> r;
  std::vector<Vec> phi;
  int checked = 0;
  for (int k = 0; k <= window + 20; ++k) {
    const double t = k * dt;
    const auto in = kairos::testing::inputs_at(s, t);
    const FollowerOutput& out = c.step(k, t, in.x, in.nbs, in.leader);
    ASSERT_TRUE(c.learning());
    const SmallVec grad = basis.gradient(out.chi, out.weights);
    double rk = penalty(out.chi) + saturated_utility(out.command, s.control.u_bar, s.control.r) -
                adversary_cost(gamma, s.cost.t_self, 1.0, kappa * input_diagonal(s.disturbance_matrix, 0, in.x),
                               kappa * input_diagonal(s.input_matrix, 0, in.x), grad);
    for (std::size_t q = 0; q < ids.size(); ++q)
      rk += saturated_utility(in.nbs[q].last_command, s.control.u_bar, s.control.r_neighbour) -
            adversary_cost(gamma, s.cost.t_neighbour, -s.graph.a(0, ids[q]), in.nbs[q].disturbance_diagonal,
                           in.nbs[q].input_diagonal, grad);
    r.push_back(rk);
    phi.push_back(basis.features(out.chi));
    if (k < window) {
      EXPECT_TRUE(std::isnan(out.residual)) << "no full window at step " << k;
      continue;
    }
    double rho = 0.5 * (r[static_cast<std::size_t>(k - window)] + r[static_cast<std::size_t>(k)]);
    for (int j = k - window + 1; j < k; ++j) rho += r[static_cast<std::size_t>(j)];
    rho *= dt;
    const double expected = out.weights.dot(phi[static_cast<std::size_t>(k)] - phi[static_cast<std::size_t>(k - window)]) + rho;
    EXPECT_NEAR(out.residual, expected, 1e-9 * std::max(1.0, std::abs(expected))) << "step " << k;
    ++checked;
  }
  EXPECT_EQ(checked, 21);
}
