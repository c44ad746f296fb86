// The structured quadratic critic, the least-squares policy evaluation, the
// sampled-data gain cap and the bowl projection (policy_iteration.hpp), and
// the run's cost accounting (RunStatistics) against closed forms.
#include <gtest/gtest.h>

#include <cmath>

#include "kairos/agent/critic.hpp"
#include "kairos/agent/off_policy.hpp"
#include "kairos/agent/policy.hpp"
#include "kairos/agent/policy_iteration.hpp"
#include "kairos/input_model.hpp"
#include "kairos/rk4.hpp"
#include "kairos/scenario.hpp"
#include "kairos/telemetry.hpp"

using namespace kairos;
using namespace kairos::agent;

namespace {

CriticBasis bowl(const Vec& scale) {
  CriticSpec s;
  s.basis = CriticSpec::Basis::QuadraticBowl;
  s.normalisation = scale;
  s.initial_weights = Vec::Ones(3);
  return CriticBasis(s);
}

}  // namespace

TEST(QuadraticBowl, FeaturesAndJacobianMatchTheFormAndFiniteDifferences) {
  const Vec scale{{5, 4, 3, 2}};
  const auto b = bowl(scale);
  ASSERT_EQ(b.size(), 3);
  const Vec chi{{1.3, -2.1, 0.7, 0.4}};
  const Vec p = chi.head(2).cwiseQuotient(scale.head(2)), v = chi.tail(2).cwiseQuotient(scale.tail(2));
  const Vec phi = b.features(chi);
  EXPECT_DOUBLE_EQ(phi(0), p.squaredNorm());
  EXPECT_DOUBLE_EQ(phi(1), p.dot(v));
  EXPECT_DOUBLE_EQ(phi(2), v.squaredNorm());
  const Mat jac = b.jacobian(chi);
  for (int c = 0; c < 4; ++c) {
    Vec e = Vec::Zero(4);
    e(c) = 1e-6;
    const Vec fd = (b.features(chi + e) - b.features(chi - e)) / 2e-6;
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(jac(k, c), fd(k), 1e-8) << "k " << k << " c " << c;
  }
}

// A double integrator p' = v, v' = g u under pi = -kp p - kv v (cost p^2 + v^2 + r u^2,
// u_bar huge): its value is x^T P x (Lyapunov). In the quadratic_bowl basis
// with unit scales (m = 1) that is W* = [P11, 2 P12, P22]; the weighted least
// squares on exploring off-policy windows must find it, at g != 1.
TEST(PolicyEvaluation, RecoversTheLyapunovValueFromExploringWindows) {
  const double g = 2.0, kp = 1.0, kv = 1.5, r = 1.0, ubar = 1e4, dt = 1e-3;
  const double a = g * kp, bb = g * kv;
  const double q11 = 1 + r * kp * kp, q12 = r * kp * kv, q22 = 1 + r * kv * kv;
  const double p12 = q11 / (2 * a), p22 = (2 * p12 + q22) / (2 * bb), p11 = a * p22 + bb * p12 - q12;
  const Vec w_star{{p11, 2 * p12, p22}};
  const auto basis = bowl(Vec::Ones(2));
  const TargetPolicy pi = [&](const Vec& x, const Vec&) { return Vec::Constant(1, -kp * x(0) - kv * x(1)); };
  const StatePenalty q{Vec::Ones(2), 0.0, 1, 1, 0.65, 1.35};
  std::vector<OffPolicySample> samples;
  for (int w = 0; w < 12; ++w) {
    Vec x{{2.0 * std::cos(w), 1.5 * std::sin(2.0 * w)}};
    std::vector<WindowPoint> pts;
    for (int k = 0; k <= 250; ++k) {
      const double t = 0.1 * w + k * dt;
      const double u = -kp * x(0) - kv * x(1) + 0.8 * (std::sin(3 * t) + 0.6 * std::cos(7 * t));
      pts.push_back({x, Vec::Constant(1, u), Vec::Constant(1, g), Vec::Zero(2)});
      x = rk4_step([&](double, const Vec& s) { return Vec{{s(1), g * u}}; }, t, x, dt);
    }
    samples.push_back(off_policy_sample(basis, pts, dt, pi, q, Vec::Constant(1, ubar), Vec::Constant(1, r)));
  }
  const auto e = evaluate_policy(samples);
  ASSERT_TRUE(e.has_value());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(e->weights(k), w_star(k), 2e-3 * w_star.norm()) << k;
  EXPECT_LT(e->residual_ratio, 1e-2);
  EXPECT_GT(e->inverse_condition, 1e-3);
  // Too few windows for three weights: no evaluation.
  EXPECT_FALSE(evaluate_policy({samples[0], samples[1]}).has_value());
  // Without exploration, windows from one state under pi repeat each other:
  // the informativity collapses.
  std::vector<OffPolicySample> lazy;
  for (int w = 0; w < 12; ++w) {
    Vec x{{2.0, 0.0}};
    std::vector<WindowPoint> pts;
    for (int k = 0; k <= 250; ++k) {
      const double u = -kp * x(0) - kv * x(1);
      pts.push_back({x, Vec::Constant(1, u), Vec::Constant(1, g), Vec::Zero(2)});
      if (k < 250) x = rk4_step([&](double, const Vec& s) { return Vec{{s(1), g * u}}; }, 0, x, dt);
    }
    lazy.push_back(off_policy_sample(basis, pts, dt, pi, q, Vec::Constant(1, ubar), Vec::Constant(1, r)));
  }
  const auto l = evaluate_policy(lazy);
  ASSERT_TRUE(l.has_value());
  EXPECT_LT(l->inverse_condition, 1e-6 * e->inverse_condition);
}

// At the cap, the linearised sampled velocity loop has Ts * G^2 u_bar k_z 2c / s_v^2 = margin exactly.
TEST(PolicyIteration, VelocityWeightCapIsTheSampledDataGainLimit) {
  const Vec u_bar{{40, 30}}, r{{0.08, 0.1}}, gbar{{3.4 * 1.08, 3.4 * 1.03}}, sv{{3, 2}};
  const double dt = 0.01, margin = 0.95;
  const double c = velocity_weight_cap(margin, dt, u_bar, r, gbar, sv);
  double worst = 0.0;
  for (int l = 0; l < 2; ++l) {
    const double kz = 1.0 / (2 * u_bar(l) * r(l));
    worst = std::max(worst, dt * gbar(l) * gbar(l) * u_bar(l) * kz * 2 * c / (sv(l) * sv(l)));
  }
  EXPECT_NEAR(worst, margin, 1e-12);
  // The paper scenario's agent 1 (kappa 3.4, g <= 1.08, s_v = 3): the research note's 0.95 / (Ts U k_z G^2 2/9).
  const double note = 0.95 / (0.01 * 40 * (1 / (2 * 40 * 0.08)) * std::pow(3.4 * 1.08, 2) * 2 / 9);
  EXPECT_NEAR(velocity_weight_cap(0.95, 0.01, Vec::Constant(2, 40), Vec::Constant(2, 0.08), Vec::Constant(2, 3.4 * 1.08),
                                  Vec::Constant(2, 3)),
              note, 1e-12);
}

TEST(PolicyIteration, ProjectionKeepsABowlAndRefusesASaddle) {
  const auto ok = project_to_bowl(Vec{{4, 1, 2}}, 10);
  EXPECT_TRUE(ok.refusal.empty());
  EXPECT_FALSE(ok.capped);
  EXPECT_EQ(ok.weights, (Vec{{4, 1, 2}}));
  const auto capped = project_to_bowl(Vec{{4, 7, 20}}, 3);
  EXPECT_TRUE(capped.capped);
  EXPECT_DOUBLE_EQ(capped.weights(2), 3);
  EXPECT_NEAR(capped.weights(1), 0.98 * 2 * std::sqrt(12.0), 1e-12);  // b clamped to the margin
  EXPECT_NE(project_to_bowl(Vec{{4, 1, -2}}, 10).refusal.find("velocity weight"), std::string::npos);
  EXPECT_NE(project_to_bowl(Vec{{-4, 1, 2}}, 10).refusal.find("position weight"), std::string::npos);
}

// J_i = int Q_ii(chi_i) + U(u_i) dt against closed forms: every follower at
// offset + y(t), y = c e^{-t}, and a still leader at 0, so chi_i = b_i y
// (the neighbour terms cancel); a constant command u. With lambda_x:
// int |chi|^(2 gamma) = (b |c|)^(2 gamma) (1 - e^(-2 gamma T)) / (2 gamma).
TEST(CostAccounting, MatchesTheClosedFormIntegralAndTheHandOverWindow) {
  const auto s = load_scenario(std::string(KAIROS_SOURCE_DIR) + "/deploy/scenarios/paper-baseline.yaml");
  const double lambda_x = 0.7, dt = s.time.dt, T = 3.0;
  const Vec c{{2.0, -1.0, 0.5, 0.3}}, u{{12.0, -25.0}};
  RunStatistics st(s, lambda_x);
  const int N = s.followers_count();
  std::vector<double> at_07(static_cast<std::size_t>(N));
  const long steps = std::lround(T / dt);
  for (long k = 0; k <= steps; ++k) {
    const double t = k * dt;
    StepRecord r;
    r.k = k;
    r.t = t;
    r.leader = Vec::Zero(s.n);
    for (int i = 0; i < N; ++i) {
      FollowerRecord f;
      f.x = s.followers[static_cast<std::size_t>(i)].offset + c * std::exp(-t);
      f.command = u;
      f.attack = Vec::Zero(s.m);
      f.disturbance = Vec::Zero(s.m);
      f.chi = Vec::Zero(s.n);
      f.weights = Vec::Zero(s.critic.size());
      f.handovers = (i == 1 && t >= 0.5 - 1e-9) || (i == 2 && t >= 0.7 - 1e-9) ? 1 : 0;
      r.followers.push_back(f);
    }
    st.add(r);
    if (std::abs(t - 0.7) < 1e-9)
      for (int i = 0; i < N; ++i) at_07[static_cast<std::size_t>(i)] = r.followers[static_cast<std::size_t>(i)].cost;
  }
  auto closed = [&](double b, double t0, double t1) {
    const double qc = c.cwiseAbs2().dot(s.cost.q), nc = b * c.norm();
    auto two_power = [&](double gamma, double kappa) {
      return kappa * std::pow(nc, 2 * gamma) * (std::exp(-2 * gamma * t0) - std::exp(-2 * gamma * t1)) / (2 * gamma);
    };
    const double gamma1 = s.learning.gamma1, nu = 0.5 * (s.learning.gamma2 + 1);
    const double state = b * b * qc * (std::exp(-2 * t0) - std::exp(-2 * t1)) / 2 +
                         lambda_x * (two_power(gamma1, s.cost.kappa1) + two_power(nu, s.cost.kappa2));
    return state + (t1 - t0) * saturated_utility(u, s.control.u_bar, s.control.r);
  };
  const auto cost = st.cost();
  double total = 0.0;
  for (int i = 0; i < N; ++i) {
    const double expect = closed(s.graph.b(i), 0.0, T);
    EXPECT_NEAR(cost.per_agent[static_cast<std::size_t>(i)], expect, 1e-4 * expect) << "agent " << i + 1;
    total += expect;
  }
  EXPECT_NEAR(cost.total, total, 1e-4 * total);
  // Hand-overs: agent 2 at 0.5 s, agent 3 at 0.7 s: the window starts at the latest, 0.7 s.
  ASSERT_TRUE(cost.latest_first_handover_s.has_value());
  EXPECT_NEAR(*cost.latest_first_handover_s, 0.7, 1e-9);
  EXPECT_NEAR(*cost.earliest_first_handover_s, 0.5, 1e-9);
  EXPECT_EQ(cost.agents_handed_over, 2);
  for (int i = 0; i < N; ++i) {
    const double expect = closed(s.graph.b(i), 0.7, T);
    EXPECT_NEAR(cost.after_handover_per_agent[static_cast<std::size_t>(i)], expect, 1e-4 * expect) << "agent " << i + 1;
    EXPECT_NEAR(cost.after_handover_per_agent[static_cast<std::size_t>(i)],
                cost.per_agent[static_cast<std::size_t>(i)] - at_07[static_cast<std::size_t>(i)], 1e-9);
  }
}

// damping_ratio against the closed loop itself: the double integrator
// chi_p' = chi_v, chi_v' = G u(chi) under the greedy policy of the critic,
// linearised at chi = 0 by finite differences of saturated_policy, has
// zeta = -trace / (2 sqrt(det)) on each axis.
TEST(PolicyIteration, DampingRatioIsTheLinearisedClosedLoops) {
  CriticSpec spec;
  spec.basis = CriticSpec::Basis::QuadraticBowl;
  spec.normalisation = Vec{{5.0, 5.0, 3.0, 3.0}};
  spec.initial_weights = Vec::Ones(3);
  const CriticBasis basis(spec);
  const Vec u_bar{{40.0, 40.0}}, r{{0.08, 0.08}};
  for (const Vec& w : {Vec{{234.57, 7.48, 0.22}}, Vec{{374.85, 6.04, 1.68}}, Vec{{30.0, 20.0, 10.0}}})
    for (double G : {1.0, 2.9}) {
      const Mat g = velocity_channel_matrix(Vec::Constant(2, G));
      const auto u = [&](const Vec& chi) { return saturated_policy(u_bar, r, g, basis.jacobian(chi).transpose() * w); };
      const double h = 1e-7;
      Vec dp = Vec::Zero(4), dv = Vec::Zero(4);
      dp(0) = h, dv(2) = h;
      const double du_dp = (u(dp)(0) - u(-dp)(0)) / (2 * h), du_dv = (u(dv)(0) - u(-dv)(0)) / (2 * h);
      const double trace = G * du_dv, det = -G * du_dp;  // A = [[0, 1], [G du/dp, G du/dv]]
      const double zeta = -trace / (2 * std::sqrt(det));
      EXPECT_NEAR(damping_ratio(w, G, 0.08, 5.0, 3.0) / zeta, 1.0, 1e-5) << w.transpose() << ", G = " << G;
    }
  EXPECT_TRUE(std::isinf(damping_ratio(Vec{{1.0, 0.0, 1.0}}, 1.0, 0.08, 5.0, 3.0)));
}
