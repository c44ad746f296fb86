#pragma once
// sin and cos for the world's side of a run: the plant's true dynamics
// (plant::drift, input_diagonal), its disturbances and forcing, and the
// attacker's signals. Evaluated at every RK4 stage of every follower, libm's
// sin was about a third of a kairos-sim run (docs/benchmarks.md, "Trig of
// the plant"). The leader keeps libm's cos: a leader written elsewhere (the
// Cyclone DDS peer of it.interop, in C) must compute the same reference bit
// for bit.
//
// x = n (pi/2) + r with |r| <= pi/4 (pi/2 split in three parts of 33, 33 and
// 53 bits, so n (pi/2) is exact to about 2^-99 for |x| < 1e5), then the
// Taylor polynomials of sin and cos in r (truncation below 1e-16 on
// [-pi/4, pi/4]) and the quadrant. Within 2 ulp of libm's results
// (tests/test_trig.cpp); twice as fast. |x| >= 1e5, inf and nan go to libm.
#include <cmath>

namespace kairos::trig {

namespace detail {
inline constexpr double kTwoOverPi = 0.6366197723675814;
inline constexpr double kHalfPi1 = 1.5707963267341256, kHalfPi2 = 6.077100506303966e-11, kHalfPi3 = 2.0222662487959506e-21;
inline constexpr double kLimit = 1e5;

inline double sin_on_quarter(double r) {  // sin r, |r| <= pi/4: r - r^3/3! + ... - r^15/15!
  const double z = r * r;
  return r + r * z * (-1.0 / 6 + z * (1.0 / 120 + z * (-1.0 / 5040 + z * (1.0 / 362880 + z * (-1.0 / 39916800 +
                      z * (1.0 / 6227020800 + z * (-1.0 / 1307674368000.0)))))));
}
inline double cos_on_quarter(double r) {  // cos r, |r| <= pi/4: 1 - r^2/2! + ... + r^16/16!
  const double z = r * r;
  return 1.0 - 0.5 * z + z * z * (1.0 / 24 + z * (-1.0 / 720 + z * (1.0 / 40320 + z * (-1.0 / 3628800 +
                      z * (1.0 / 479001600 + z * (-1.0 / 87178291200.0 + z * (1.0 / 20922789888000.0)))))));
}
/// sin(x + quarter_turns pi/2), |x| < kLimit.
inline double sin_shifted(double x, int quarter_turns) {
  const double n = std::nearbyint(x * kTwoOverPi);
  const double r = ((x - n * kHalfPi1) - n * kHalfPi2) - n * kHalfPi3;
  switch ((static_cast<int>(n) + quarter_turns) & 3) {
    case 0: return sin_on_quarter(r);
    case 1: return cos_on_quarter(r);
    case 2: return -sin_on_quarter(r);
    default: return -cos_on_quarter(r);
  }
}
}  // namespace detail

inline double sin(double x) { return std::abs(x) < detail::kLimit ? detail::sin_shifted(x, 0) : std::sin(x); }
inline double cos(double x) { return std::abs(x) < detail::kLimit ? detail::sin_shifted(x, 1) : std::cos(x); }

/// sin x and cos x from one reduction: each equals sin(x) and cos(x) above.
inline void sincos(double x, double& s, double& c) {
  if (!(std::abs(x) < detail::kLimit)) {
    s = std::sin(x), c = std::cos(x);
    return;
  }
  using namespace detail;
  const double n = std::nearbyint(x * kTwoOverPi);
  const double r = ((x - n * kHalfPi1) - n * kHalfPi2) - n * kHalfPi3;
  const double sr = sin_on_quarter(r), cr = cos_on_quarter(r);
  switch (static_cast<int>(n) & 3) {
    case 0: s = sr, c = cr; break;
    case 1: s = cr, c = -sr; break;
    case 2: s = -sr, c = -cr; break;
    default: s = -cr, c = sr; break;
  }
}

}  // namespace kairos::trig
