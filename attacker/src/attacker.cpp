#include "kairos/attacker/attacker.hpp"

#include <algorithm>
#include <cmath>

#include "kairos/faults.hpp"
#include "kairos/input_model.hpp"

namespace kairos::attacker {

SmallVec Attacker::shape_value(const AttackSpec& a, double t) const {
  const int m = scenario_.m;
  using S = AttackSpec::Shape;
  switch (a.shape) {
    case S::DecayingSinusoids: return a.signal.value(t);
    case S::Constant: return a.value;
    case S::Ramp: return a.value + a.slope * (t - a.start);
    case S::Random: {
      const auto k = static_cast<std::uint64_t>(std::llround(t / scenario_.time.dt));
      SmallVec u(m);
      for (int c = 0; c < m; ++c)
        u(c) = a.amplitude(c) * (2.0 * seeded_uniform(a.seed, static_cast<std::uint64_t>(a.target), k, static_cast<std::uint64_t>(c), 7) - 1.0);
      return u;
    }
    case S::Replay: {
      const long row = std::llround((t - a.delay) / a.recording_dt);
      if (row < 0 || row >= static_cast<long>(a.recording.size())) return SmallVec::Zero(m);
      return a.gain * a.recording[static_cast<std::size_t>(row)];
    }
  }
  return SmallVec::Zero(m);
}

SmallVec Attacker::injection(int index, double t) const {
  SmallVec u = SmallVec::Zero(scenario_.m);
  for (const auto& a : scenario_.attacks)
    if (a.target == index + 1 && a.active(t)) u += shape_value(a, t);
  return u;
}

bool Attacker::active(int index, double t) const {
  return std::any_of(scenario_.attacks.begin(), scenario_.attacks.end(),
                     [&](const AttackSpec& a) { return a.target == index + 1 && a.active(t); });
}

Spoofer::Spoofer(const Scenario& s) : scenario_(s), leader_(s.leader, s.time.dt) {}

const SpoofSpec* Spoofer::active(BusTopic topic, int victim, long k) const {
  const double t = static_cast<double>(k) * scenario_.time.dt;
  for (const auto& sp : scenario_.faults.spoof)
    if (sp.topic == topic && sp.victim == victim && sp.active(t)) return &sp;
  return nullptr;
}

std::optional<NeighbourStatus> Spoofer::forged_status(int victim, long k) {
  const SpoofSpec* sp = active(BusTopic::Status, victim, k);
  if (!sp) return std::nullopt;
  while (leader_step_ < k) leader_.step(), ++leader_step_;
  const int index = victim - 1;
  const Vec shifted = leader_.state() + sp->bias;
  const Vec x = shifted + scenario_.followers[static_cast<std::size_t>(index)].offset;
  return NeighbourStatus{victim, shifted, input_diagonal(scenario_.input_matrix, index, x),
                                input_diagonal(scenario_.disturbance_matrix, index, x), Vec::Zero(scenario_.m)};
}

std::optional<Vec> Spoofer::forged_command(int victim, long k) const {
  const SpoofSpec* sp = active(BusTopic::Command, victim, k);
  if (!sp) return std::nullopt;
  return sp->bias;
}

}  // namespace kairos::attacker
