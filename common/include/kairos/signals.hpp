#pragma once
// Exogenous signal shapes: the paper's decaying sums of sinusoids, used for
// the disturbance omega_i(t) and the actuator FDI signal u_ai(t).
//
//   s_c(t) = exp(-decay (t - start)) * sum_l amp_l * trig_l(freq_l t + phase_l)
//            for start <= t < stop, and 0 otherwise,
//
// with trig_l in {sin, cos} and the absolute time t inside the sinusoid (as
// in Section VI of the paper).
#include <limits>
#include <string>
#include <vector>

#include "kairos/linalg.hpp"

namespace kairos {

struct SinusoidTerm {
  enum class Kind { Sin, Cos };
  Kind kind = Kind::Sin;
  double amplitude = 0.0;
  double frequency = 0.0;  ///< rad/s
  double phase = 0.0;      ///< rad
};

struct DecayingSinusoids {
  double start = 0.0;
  double stop = std::numeric_limits<double>::infinity();
  double decay = 0.0;                                 ///< 1/s, >= 0
  std::vector<std::vector<SinusoidTerm>> channels;  ///< one list of terms per output channel

  int dimension() const { return static_cast<int>(channels.size()); }
  bool active(double t) const { return t >= start && t < stop; }
  /// The signal at time t; zero outside [start, stop). At most kMaxStateDim channels.
  SmallVec value(double t) const;
  /// Upper bound of |s_c(t)| over all t, per channel (sum of amplitudes).
  Vec amplitude_bound() const;
};

/// A DecayingSinusoids over one RK4 step [t, t + h]: its values at t,
/// t + h/2 and t + h (RK4's three times) from one sin and cos per term, at
/// t. Those at t + h/2 and t + h are the ones at t rotated by omega h/2,
/// once and twice (sin(a + b) = sin a cos b + cos a sin b), under the
/// envelope times exp(-decay h/2): value()'s numbers to a few ulp, with a
/// third of its sin/cos calls and one exp instead of three.
class SinusoidsOverStep {
 public:
  SinusoidsOverStep(const DecayingSinusoids& signal, double h);
  /// s(t), s(t + h/2), s(t + h); each zero where the signal is not active.
  void evaluate(double t, SmallVec& at_t, SmallVec& at_half, SmallVec& at_end) const;

 private:
  struct Rotation {
    double cos_half, sin_half;  ///< of omega h/2
  };
  DecayingSinusoids signal_;
  double h_, envelope_half_;                 ///< exp(-decay h/2)
  std::vector<std::vector<Rotation>> rotations_;  ///< per channel, per term
};

}  // namespace kairos
