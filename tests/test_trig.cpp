// kairos::trig (trig.hpp) against libm: within 2 ulp over the arguments
// the plant meets and far beyond, at the quadrant boundaries and near the
// zeros, and libm's own answer past the range limit.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "kairos/trig.hpp"

namespace kairos {
namespace {

// |a - b| in units of b's last place.
double ulps(double a, double b) {
  const double ulp = std::nextafter(std::abs(b), std::numeric_limits<double>::infinity()) - std::abs(b);
  return std::abs(a - b) / ulp;
}

TEST(Trig, WithinTwoUlpOfLibmOverEveryRange) {
  std::mt19937_64 gen(7);
  for (const double range : {1.0, 10.0, 1e3, 99999.0}) {
    std::uniform_real_distribution<double> arg(-range, range);
    double worst_sin = 0, worst_cos = 0;
    for (int i = 0; i < 200000; ++i) {
      const double x = arg(gen);
      worst_sin = std::max(worst_sin, ulps(trig::sin(x), std::sin(x)));
      worst_cos = std::max(worst_cos, ulps(trig::cos(x), std::cos(x)));
    }
    EXPECT_LE(worst_sin, 2.0) << "|x| <= " << range;
    EXPECT_LE(worst_cos, 2.0) << "|x| <= " << range;
  }
}

TEST(Trig, QuadrantBoundariesAndZeros) {
  for (int n = -400; n <= 400; ++n) {
    for (const double off : {-1e-9, 0.0, 1e-9}) {
      const double x = n * (std::numbers::pi / 4) + off;  // both sides of every octant boundary
      EXPECT_LE(ulps(trig::sin(x), std::sin(x)), 2.0) << x;
      EXPECT_LE(ulps(trig::cos(x), std::cos(x)), 2.0) << x;
    }
  }
  EXPECT_EQ(trig::sin(0.0), 0.0);
  EXPECT_EQ(trig::cos(0.0), 1.0);
  EXPECT_LE(ulps(trig::sin(1e-300), 1e-300), 0.5);
}

TEST(Trig, PastTheRangeLimitItIsLibm) {
  for (const double x : {1e5, -1e5, 3.7e8, 1e300}) {
    EXPECT_EQ(trig::sin(x), std::sin(x)) << x;
    EXPECT_EQ(trig::cos(x), std::cos(x)) << x;
  }
  EXPECT_TRUE(std::isnan(trig::sin(std::numeric_limits<double>::infinity())));
  EXPECT_TRUE(std::isnan(trig::cos(std::numeric_limits<double>::quiet_NaN())));
}

TEST(Trig, SincosIsSinAndCos) {
  std::mt19937_64 gen(11);
  std::uniform_real_distribution<double> arg(-2e5, 2e5);  // on both sides of the range limit
  for (int i = 0; i < 100000; ++i) {
    const double x = i < 50000 ? arg(gen) / 1e4 : arg(gen);
    double s, c;
    trig::sincos(x, s, c);
    ASSERT_EQ(s, trig::sin(x)) << x;
    ASSERT_EQ(c, trig::cos(x)) << x;
  }
  double s, c;
  trig::sincos(std::numeric_limits<double>::quiet_NaN(), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

}  // namespace
}  // namespace kairos
