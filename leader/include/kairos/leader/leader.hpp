#pragma once
// The leader x0' = f0(t, x0) (eq. leader_model), integrated with RK4 at Ts.
// forced_oscillator, per axis l:
//   p0l' = v0l,   v0l' = -stiffness_l p0l - damping_l v0l + amplitude_l cos(frequency_l t + phase_l)
// (Section VI: stiffness (0.035, 0.030), damping (0.160, 0.180), amplitude
// (0.480, 0.420), frequency (0.32, 0.28), phase (0, -pi/2) for cos and sin).
#include <functional>
#include <string>
#include <vector>

#include "kairos/linalg.hpp"
#include "kairos/scenario.hpp"

namespace kairos::leader {

/// f0(t, x0).
SmallVec leader_dynamics(const LeaderSpec& spec, double t, const SmallVec& x0);

/// The steps whose x0 the leader publishes on the plant's clock tick k:
/// first..last, none when first > last. `published` is the newest step
/// published so far (-1 before the first), `steps` the run's last step.
///  - Lockstep: k, again on a repeated tick (the step protocol's recovery).
///  - Real time (`ahead`): one period ahead, x0(k+1), and x0(k) as well when
///    it was not sent yet (the first tick heard). x0 depends on time alone
///    (eq. leader_model), so x0(k+1) is known at tick k; the pinned agents
///    then hold it before the plant's state(k+1) comes, and the leader is off
///    the step's critical path (docs/runtime.md). Never beyond `steps`.
///    A leader that stalled past ticks (it hears k after k-2, say) sends the
///    steps it missed first, late but once each, so that the bus (and a
///    recording) holds every step's x0; the first tick it hears starts the
///    run for it, the past before it is not sent (a late or renewed leader).
struct Publication {
  long first;
  long last;
};
Publication steps_to_publish(long k, long published, long steps, bool ahead);

/// The participants whose readers the leader's start-up barrier awaits by
/// name: `readers` (the plant and every pinned agent). A leader that joins a
/// run under way (--joining: kairos-launch restarted it) stops awaiting,
/// once it has waited kJoiningGraceS, a reader whose participant is not on
/// the bus (`present` false: an agent killed and not yet restarted). That
/// agent waits for the run, the run for the leader: awaited, it would hold
/// the run until a timeout. The plant is always awaited.
inline constexpr double kJoiningGraceS = 1.0;
std::vector<std::string> awaited_readers(const std::vector<std::string>& readers, bool joining, double waited_s,
                                         const std::function<bool(const std::string&)>& present);

class Leader {
 public:
  Leader(const LeaderSpec& spec, double dt) : spec_(spec), dt_(dt), x_(spec.x0) {}
  const Vec& state() const { return x_; }
  double time() const { return t_; }
  void step();

 private:
  const LeaderSpec& spec_;
  double dt_;
  Vec x_;
  double t_ = 0.0;
  long k_ = 0;
};

}  // namespace kairos::leader
