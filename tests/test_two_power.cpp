// The two-power settling-time constants (Theorem 1, Lemma 2, Remark 2) and
// the inverse deadline design (Section IV), against direct integration.
#include <gtest/gtest.h>

#include <cmath>

#include "kairos/deadline.hpp"
#include "kairos/two_power.hpp"

using namespace kairos;

namespace {

// Integrates Y' = -a Y^mu - b Y^nu with RK4 until Y < floor and returns that
// time plus floor^(1-mu) / ((1-mu) a), an upper bound on the rest (Y' <= -a Y^mu).
double settle_time(const TwoPowerExponents& e, double a, double b, double y0, double floor) {
  double y = y0, t = 0;
  auto f = [&](double v) { return v <= 0 ? 0.0 : -a * std::pow(v, e.mu()) - b * std::pow(v, e.nu()); };
  while (y > floor) {
    // Step so that Y changes by at most ~0.2 % per step.
    const double h = std::min(1e-3, 2e-3 * y / std::max(1e-300, -f(y)));
    const double k1 = f(y), k2 = f(y + 0.5 * h * k1), k3 = f(y + 0.5 * h * k2), k4 = f(y + h * k3);
    y += h / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
    t += h;
    if (t > 1e6) return t;
  }
  return t + std::pow(floor, 1 - e.mu()) / ((1 - e.mu()) * a);
}

}  // namespace

TEST(TwoPower, RejectsBadExponents) {
  EXPECT_THROW(TwoPowerExponents(1.0, 1.7), std::invalid_argument);
  EXPECT_THROW(TwoPowerExponents(0.65, 1.0), std::invalid_argument);
  EXPECT_THROW(TwoPowerExponents(0.0, 2.0), std::invalid_argument);
  EXPECT_NO_THROW(TwoPowerExponents(0.65, 1.7));
}

TEST(TwoPower, ExponentIdentitiesOfRemark2) {
  const TwoPowerExponents e(0.65, 1.70);
  EXPECT_NEAR(e.a_exponent() + e.b_exponent(), 1.0, 1e-15);
  EXPECT_NEAR(e.mu() * e.a_exponent() + e.nu() * e.b_exponent(), 1.0, 1e-15);
  // frak_C_{mu,nu} and C_gamma are the same number written two ways.
  EXPECT_NEAR(e.frak_c_mu_nu(), e.c_gamma(), 1e-12);
}

TEST(TwoPower, Lemma2BoundEqualsTheoremOneWithROne) {
  const TwoPowerExponents e(0.65, 1.70);
  for (double a : {0.1, 1.0, 7.0})
    for (double b : {0.05, 1.0, 30.0})
      EXPECT_NEAR(two_power_settling_bound(e, a, b),
                  normalized_predefined_time_constant(a, b, e.mu(), e.nu(), 1.0), 1e-10 * two_power_settling_bound(e, a, b));
}

TEST(TwoPower, BoundIsTheIntegralToInfinityAndExceedsEveryFiniteStart) {
  for (auto [g1, g2] : {std::pair{0.65, 1.70}, std::pair{0.3, 2.5}, std::pair{0.9, 1.1}}) {
    const TwoPowerExponents e(g1, g2);
    for (double a : {0.2, 3.0})
      for (double b : {0.5, 4.0}) {
        const double bound = two_power_settling_bound(e, a, b);
        double prev = 0;
        for (double y0 : {1e-6, 1e-3, 1.0, 1e3, 1e6, 1e12}) {
          const double tint = two_power_settling_integral(e, a, b, y0);
          EXPECT_LT(tint, bound);
          EXPECT_GT(tint, prev);
          prev = tint;
        }
        // The integral from infinity is the bound: from Y0 = 1e30 the rest is
        // int_Y0^inf ds / (a s^mu + b s^nu) ~ Y0^(1-nu) / ((nu-1) b).
        const double y0 = 1e30, tail = std::pow(y0, 1 - e.nu()) / ((e.nu() - 1) * b);
        EXPECT_NEAR(two_power_settling_integral(e, a, b, y0) + tail, bound, 2e-3 * bound) << g1 << " " << g2;
      }
  }
}

TEST(TwoPower, IntegralMatchesDirectOdeIntegration) {
  const TwoPowerExponents e(0.65, 1.70);
  for (double y0 : {1e-2, 1.0, 100.0}) {
    const double tint = two_power_settling_integral(e, 1.3, 0.4, y0);
    // ODE time to 1e-14 plus the exact low-power tail from there.
    const double tail = std::pow(1e-14, 1 - e.mu()) / ((1 - e.mu()) * 1.3);
    const double tode = settle_time(e, 1.3, 0.4, y0, 1e-14) - tail + two_power_settling_integral(e, 1.3, 0.4, 1e-14);
    EXPECT_NEAR(tode, tint, 2e-3 * tint) << "y0 = " << y0;
  }
}

TEST(TwoPower, RootOfTheResidualEquation) {
  const TwoPowerExponents e(0.65, 1.70);
  const double s = two_power_root(e, 2.0, 0.3, 5.0);
  EXPECT_NEAR(2.0 * std::pow(s, e.mu()) + 0.3 * std::pow(s, e.nu()), 5.0, 1e-9);
  EXPECT_EQ(two_power_root(e, 2.0, 0.3, 0.0), 0.0);
}

// The state-side design: with C1 = C2 = Lambda_X (what lambda_x guarantees),
// J' = -Lambda_X (J^mu + J^nu) settles before T_X from any J(0).
TEST(DeadlineDesign, SynthesisedGainSettlesBeforeItsHorizonFromSixDecades) {
  Scenario s;
  s.learning.gamma1 = 0.65;
  s.learning.gamma2 = 1.70;
  s.learning.window = 0.25;
  s.learning.replay.stop = 8.0;
  s.deadline.t_p = 20.0;
  s.followers.resize(4);
  const auto d = design_deadline(s);
  EXPECT_NEAR(d.t_w + d.t_x + d.informativity_bound + d.t_max, d.t_p, 1e-12);
  for (double j0 : {1e-3, 1e-1, 1.0, 10.0, 1e2, 1e3}) {
    const double t = settle_time(d.exponents, d.lambda_cap_x, d.lambda_cap_x, j0, 1e-12);
    EXPECT_LT(t, d.t_x) << "J(0) = " << j0;
    // Not vacuous: the bound (1 - theta_J) T_X is what the design targets.
    EXPECT_LT(t, (1 - s.deadline.theta_j) * d.t_x + 1e-6);
  }
  // Halving the gain must lose the guarantee for a large J(0): the check can fail.
  EXPECT_GT(settle_time(d.exponents, 0.2 * d.lambda_cap_x, 0.2 * d.lambda_cap_x, 1e3, 1e-12),
            (1 - s.deadline.theta_j) * d.t_x);
}

TEST(DeadlineDesign, CriticGainScalesInverselyWithHorizonAndInformativity) {
  Scenario s;
  s.followers.resize(4);
  auto d = design_deadline(s);
  const auto g1 = critic_gain(d, s.learning, 1e-3, 80);
  const auto g2 = critic_gain(d, s.learning, 1e-2, 80);
  EXPECT_GT(g1.alpha_w, g2.alpha_w);
  // alpha_W ~ varsigma^-(A(g1+1) + B(g2+1)) = varsigma^-2 (mu A + nu B = 1).
  EXPECT_NEAR(g1.alpha_w / g2.alpha_w, 100.0, 1e-6 * 100);
  // Remark 2: the critic settling bound scales as 1/alpha_c, so alpha_W ~ 1/T_W.
  auto d2 = d;
  d2.t_w *= 2;
  EXPECT_NEAR(critic_gain(d2, s.learning, 1e-3, 80).alpha_w, g1.alpha_w / 2, 1e-9 * g1.alpha_w);
  EXPECT_TRUE(std::isinf(critic_gain(d, s.learning, 0.0, 80).alpha_required));
}

TEST(DeadlineDesign, RejectsADeadlineShorterThanTheInformativityBound) {
  Scenario s;
  s.followers.resize(4);
  s.deadline.t_p = 8.1;
  EXPECT_THROW(design_deadline(s), std::invalid_argument);
}
