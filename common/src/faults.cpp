#include "kairos/faults.hpp"

#include "kairos/process_names.hpp"

#include <algorithm>
#include <cmath>

namespace kairos {

const char* topic_name(BusTopic t) {
  switch (t) {
    case BusTopic::State: return "state";
    case BusTopic::Leader: return "leader";
    case BusTopic::Status: return "status";
    case BusTopic::Command: return "cmd";
    case BusTopic::Attack: return "attack";
  }
  return "?";
}

const char* fault_kind_name(BusFault::Kind k) {
  switch (k) {
    case BusFault::Kind::Drop: return "drop";
    case BusFault::Kind::Delay: return "delay";
    case BusFault::Kind::Duplicate: return "duplicate";
    case BusFault::Kind::Reorder: return "reorder";
    case BusFault::Kind::Freeze: return "freeze";
    case BusFault::Kind::Corrupt: return "corrupt";
  }
  return "?";
}

const char* corruption_name(BusFault::Corruption c) {
  switch (c) {
    case BusFault::Corruption::NaN: return "nan";
    case BusFault::Corruption::PosInf: return "inf";
    case BusFault::Corruption::NegInf: return "-inf";
    case BusFault::Corruption::OutOfRange: return "out_of_range";
    case BusFault::Corruption::WrongStep: return "wrong_step";
    case BusFault::Corruption::WrongSource: return "wrong_source";
    case BusFault::Corruption::WrongRun: return "wrong_run";
  }
  return "?";
}

std::string ProcessFault::name() const {
  switch (process) {
    case Process::Agent: return process_names::agent(agent);
    case Process::Leader: return process_names::kLeader;
    case Process::Attacker: return process_names::kAttacker;
  }
  return "?";
}

namespace {
std::uint64_t mix(std::uint64_t x) {  // splitmix64 finaliser
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}
long first_step_at(double t, double dt) { return static_cast<long>(std::ceil(t / dt - 1e-9)); }
}  // namespace

double seeded_uniform(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d) {
  std::uint64_t h = mix(seed);
  for (std::uint64_t v : {a, b, c, d}) h = mix(h ^ v);
  return static_cast<double>(h >> 11) * 0x1.0p-53;
}

LinkModel::LinkModel(const FaultSpec& faults, BusTopic topic, int source, int reader, double dt)
    : seed_(faults.seed),
      link_id_((static_cast<std::uint64_t>(topic) << 32) ^ (static_cast<std::uint64_t>(source) << 16) ^
               static_cast<std::uint64_t>(reader)),
      dt_(dt) {
  for (std::size_t q = 0; q < faults.bus.size(); ++q) {
    const auto& f = faults.bus[q];
    if (f.topic != topic) continue;
    if (f.source != 0 && f.source != source) continue;
    if (f.reader != 0 && f.reader != reader) continue;
    faults_.push_back({f, q});
    if (f.kind == BusFault::Kind::Delay) max_delay_ += f.delay_steps;
    if (f.kind == BusFault::Kind::Reorder) max_delay_ += 1;
  }
}

std::optional<long> LinkModel::arrival(long s) const {
  long at = s;
  for (const auto& [f, q] : faults_) {
    if (!f.active(t(s))) continue;
    switch (f.kind) {
      case BusFault::Kind::Drop:
        if (seeded_uniform(seed_, q, link_id_, static_cast<std::uint64_t>(s), 1) < f.probability) return std::nullopt;
        break;
      case BusFault::Kind::Delay: at += f.delay_steps; break;
      case BusFault::Kind::Reorder:
        if ((s - first_step_at(f.start, dt_)) % 2 == 0) at += 1;
        break;
      default: break;
    }
  }
  return at;
}

bool LinkModel::pinned(long s) const {
  for (const auto& [f, q] : faults_)
    if (f.kind == BusFault::Kind::Freeze && first_step_at(f.start, dt_) == s) return true;
  return false;
}

std::vector<Delivery> LinkModel::deliveries(long k) const {
  std::vector<Delivery> out;
  deliveries(k, out);
  return out;
}

void LinkModel::deliveries(long k, std::vector<Delivery>& out) const {
  out.clear();
  if (faults_.empty()) {
    out.push_back({k, k, std::nullopt});
    return;
  }
  for (long s = k; s >= std::max(0L, k - max_delay_); --s) {  // the newest first
    const auto at = arrival(s);
    if (!at || *at != k) continue;
    Delivery d{s, s, std::nullopt};
    int copies = 1;
    for (const auto& [f, q] : faults_) {
      if (!f.active(t(s))) continue;
      const double u = seeded_uniform(seed_, q, link_id_, static_cast<std::uint64_t>(s), 2);
      if (f.kind == BusFault::Kind::Duplicate && u < f.probability) copies = 2;
      if (f.kind == BusFault::Kind::Freeze) d.source_step = std::min(s, first_step_at(f.start, dt_));
      if (f.kind == BusFault::Kind::Corrupt && u < f.probability) d.corruption = f.corruption;
    }
    for (int c = 0; c < copies; ++c) out.push_back(d);
  }
}

}  // namespace kairos
