#include "kairos/leader/leader.hpp"

#include <algorithm>
#include <cmath>

#include "kairos/process_names.hpp"
#include "kairos/rk4.hpp"

namespace kairos::leader {

SmallVec leader_dynamics(const LeaderSpec& s, double t, const SmallVec& x) {
  const auto m = x.size() / 2;
  SmallVec f(x.size());
  f.head(m) = x.tail(m);
  for (Eigen::Index l = 0; l < m; ++l)
    f(m + l) = -s.stiffness(l) * x(l) - s.damping(l) * x(m + l) + s.amplitude(l) * std::cos(s.frequency(l) * t + s.phase(l));
  return f;
}

Publication steps_to_publish(long k, long published, long steps, bool ahead) {
  if (!ahead) return {k, k};
  // The first tick heard (published < 0) starts there: a leader that joins
  // late or is renewed does not send the past. After that every step goes
  // out once, the ones of ticks missed while stalled as well.
  const long first = published < 0 ? k : published + 1;
  return {first, std::min(k + 1, steps)};
}

std::vector<std::string> awaited_readers(const std::vector<std::string>& readers, bool joining, double waited_s,
                                         const std::function<bool(const std::string&)>& present) {
  if (!joining || waited_s < kJoiningGraceS) return readers;
  std::vector<std::string> out;
  for (const auto& r : readers)
    if (r == process_names::kPlant || present(r)) out.push_back(r);
  return out;
}

void Leader::step() {
  x_ = rk4_step([this](double t, const SmallVec& x) { return leader_dynamics(spec_, t, x); }, t_, SmallVec(x_), dt_);
  ++k_;
  t_ = static_cast<double>(k_) * dt_;
}

}  // namespace kairos::leader
