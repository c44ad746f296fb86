#include "kairos/signals.hpp"

#include <cmath>

#include "kairos/trig.hpp"

namespace kairos {

SmallVec DecayingSinusoids::value(double t) const {
  SmallVec out = SmallVec::Zero(dimension());
  if (!active(t)) return out;
  const double envelope = std::exp(-decay * (t - start));
  for (int c = 0; c < dimension(); ++c) {
    double s = 0.0;
    for (const auto& term : channels[static_cast<std::size_t>(c)]) {
      const double arg = term.frequency * t + term.phase;
      s += term.amplitude * (term.kind == SinusoidTerm::Kind::Sin ? trig::sin(arg) : trig::cos(arg));
    }
    out(c) = envelope * s;
  }
  return out;
}

SinusoidsOverStep::SinusoidsOverStep(const DecayingSinusoids& signal, double h)
    : signal_(signal), h_(h), envelope_half_(std::exp(-signal.decay * 0.5 * h)) {
  for (const auto& channel : signal_.channels) {
    auto& r = rotations_.emplace_back();
    for (const auto& term : channel) r.push_back({std::cos(0.5 * h * term.frequency), std::sin(0.5 * h * term.frequency)});
  }
}

void SinusoidsOverStep::evaluate(double t, SmallVec& at_t, SmallVec& at_half, SmallVec& at_end) const {
  const int n = signal_.dimension();
  at_t.setZero(n), at_half.setZero(n), at_end.setZero(n);
  const double t_half = t + 0.5 * h_, t_end = t + h_;  // RK4's own expressions for its times
  const bool a0 = signal_.active(t), a1 = signal_.active(t_half), a2 = signal_.active(t_end);
  if (!a0 && !a1 && !a2) return;
  // The envelope at each time; directly where the step crosses start or
  // stop (before start, exp(-decay (t - start)) may overflow).
  double e0, e1, e2;
  if (a0 && a1 && a2) {
    e0 = std::exp(-signal_.decay * (t - signal_.start)), e1 = e0 * envelope_half_, e2 = e1 * envelope_half_;
  } else {
    auto envelope = [&](bool active, double at) { return active ? std::exp(-signal_.decay * (at - signal_.start)) : 0.0; };
    e0 = envelope(a0, t), e1 = envelope(a1, t_half), e2 = envelope(a2, t_end);
  }
  for (int c = 0; c < n; ++c) {
    const auto& terms = signal_.channels[static_cast<std::size_t>(c)];
    const auto& rotations = rotations_[static_cast<std::size_t>(c)];
    double s0 = 0, s1 = 0, s2 = 0;
    for (std::size_t q = 0; q < terms.size(); ++q) {
      const auto& term = terms[q];
      const auto& r = rotations[q];
      double sin0, cos0;
      trig::sincos(term.frequency * t + term.phase, sin0, cos0);
      const double sin1 = sin0 * r.cos_half + cos0 * r.sin_half, cos1 = cos0 * r.cos_half - sin0 * r.sin_half;
      const double sin2 = sin1 * r.cos_half + cos1 * r.sin_half, cos2 = cos1 * r.cos_half - sin1 * r.sin_half;
      const bool is_sin = term.kind == SinusoidTerm::Kind::Sin;
      s0 += term.amplitude * (is_sin ? sin0 : cos0);
      s1 += term.amplitude * (is_sin ? sin1 : cos1);
      s2 += term.amplitude * (is_sin ? sin2 : cos2);
    }
    at_t(c) = e0 * s0, at_half(c) = e1 * s1, at_end(c) = e2 * s2;
  }
}

Vec DecayingSinusoids::amplitude_bound() const {
  Vec out = Vec::Zero(dimension());
  for (int c = 0; c < dimension(); ++c)
    for (const auto& term : channels[static_cast<std::size_t>(c)]) out(c) += std::abs(term.amplitude);
  return out;
}

}  // namespace kairos
