#include "kairos/signals.hpp"

#include <cmath>

namespace kairos {

SmallVec DecayingSinusoids::value(double t) const {
  SmallVec out = SmallVec::Zero(dimension());
  if (!active(t)) return out;
  const double envelope = std::exp(-decay * (t - start));
  for (int c = 0; c < dimension(); ++c) {
    double s = 0.0;
    for (const auto& term : channels[static_cast<std::size_t>(c)]) {
      const double arg = term.frequency * t + term.phase;
      s += term.amplitude * (term.kind == SinusoidTerm::Kind::Sin ? std::sin(arg) : std::cos(arg));
    }
    out(c) = envelope * s;
  }
  return out;
}

Vec DecayingSinusoids::amplitude_bound() const {
  Vec out = Vec::Zero(dimension());
  for (int c = 0; c < dimension(); ++c)
    for (const auto& term : channels[static_cast<std::size_t>(c)]) out(c) += std::abs(term.amplitude);
  return out;
}

}  // namespace kairos
