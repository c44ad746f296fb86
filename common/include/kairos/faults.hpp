#pragma once
// Fault experiments (DESIGN.md §7): the bus's limits, the scheduled faults of
// a scenario, and the deterministic link model that both kairos-sim and the
// processes apply, so that one seed gives one run in either.
//
// A *link* is one reader of one topic: (topic, source follower, reader),
// e.g. the status of follower 3 as read by follower 1. Bus faults act on the
// receiving side of a link, after the transport and before validation: the
// link receives the true sample of step k (the lockstep protocol waits for
// it, so a transport loss recovered by a step repeat never looks like an
// injected one) and the model decides, from the seed alone, what the reader
// is handed at step k:
//
//   drop       the sample of step k is not delivered (probability p)
//   delay      it is delivered at step k + d
//   duplicate  it is delivered twice
//   reorder    the samples of steps k, k+1 of each pair arrive as k+1, k
//   freeze     a stuck writer: the payload of the window's first step, with
//              the current stamp (validation cannot tell; the effect shows)
//   corrupt    a field is made NaN, +-Inf or out of range, or the stamp gets
//              a wrong step, source or run id (validation must catch it)
//
// Process faults (kill, restart) are performed by kairos-launch; spoofing by
// kairos-attacker publishing on another agent's topic.
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "kairos/linalg.hpp"

namespace kairos {

/// What readers accept and what the plant does for a silent agent.
struct BusSpec {
  enum class SilentAgent { Zero, HoldLast };
  double state_bound = 1e6;     ///< |x| entries above this are rejected (state, leader, status)
  SilentAgent silent_agent = SilentAgent::Zero;  ///< the plant's fallback when cmd(k) is missing
  double hold_limit = 1.0;      ///< s a held command is applied before it falls back to zero
  double checkpoint_period = 0.5;  ///< s of run time between agent checkpoints (and on every stored sample)
};

enum class BusTopic { State, Leader, Status, Command, Attack };
const char* topic_name(BusTopic t);

struct BusFault {
  enum class Kind { Drop, Delay, Duplicate, Reorder, Freeze, Corrupt };
  enum class Corruption { NaN, PosInf, NegInf, OutOfRange, WrongStep, WrongSource, WrongRun };
  Kind kind = Kind::Drop;
  BusTopic topic = BusTopic::Status;
  int source = 0;  ///< follower whose topic it is (0: every follower; the leader topic has none)
  int reader = 0;  ///< receiving follower for status and leader (0: every reader)
  double start = 0.0, duration = 0.0;  ///< s; active on steps with start <= t_k < start + duration
  double probability = 1.0;  ///< per step, for drop, duplicate, corrupt
  int delay_steps = 1;       ///< delay
  Corruption corruption = Corruption::NaN;
  bool active(double t) const { return t >= start - 1e-12 && t < start + duration - 1e-12; }
};
const char* fault_kind_name(BusFault::Kind k);
const char* corruption_name(BusFault::Corruption c);

struct ProcessFault {
  enum class Process { Agent, Leader, Attacker };
  Process process = Process::Agent;
  int agent = 0;         ///< follower id for Process::Agent
  double at = 0.0;       ///< s: SIGKILL when the run reaches this time
  std::optional<double> restart_after;  ///< s of run time; none: stays dead
  std::string name() const;  ///< kairos-agent-2, kairos-leader, kairos-attacker
};

/// The attacker publishes on another agent's topic (security off: it works).
struct SpoofSpec {
  BusTopic topic = BusTopic::Status;  ///< Status or Command
  int victim = 0;                     ///< follower id
  double start = 0.0, duration = 0.0;
  Vec bias;  ///< status: the victim claims x0 + bias (n); cmd: the forged command (m)
  bool active(double t) const { return t >= start - 1e-12 && t < start + duration - 1e-12; }
};

struct FaultSpec {
  std::uint64_t seed = 1;
  std::vector<BusFault> bus;
  std::vector<ProcessFault> process;
  std::vector<SpoofSpec> spoof;
  bool empty() const { return bus.empty() && process.empty() && spoof.empty(); }
};

/// A uniform number in [0, 1) from (seed, a, b, c, d): the same inputs give
/// the same number on every machine (splitmix64 mixing).
double seeded_uniform(std::uint64_t seed, std::uint64_t a, std::uint64_t b, std::uint64_t c, std::uint64_t d);

/// One delivery to a reader at a step: the true sample of `source_step`,
/// possibly restamped (freeze) or corrupted.
struct Delivery {
  long source_step = 0;
  long stamp_step = 0;  ///< the step written in the delivered stamp
  std::optional<BusFault::Corruption> corruption;
};

/// The fault model of one link (pure, no transport). Reader ids: follower
/// ids, 0 for the plant.
class LinkModel {
 public:
  LinkModel(const FaultSpec& faults, BusTopic topic, int source, int reader, double dt);
  /// True when no fault is scheduled on this link (the model is the identity).
  bool identity() const { return faults_.empty(); }
  /// What the reader is handed at step k, in arrival order.
  std::vector<Delivery> deliveries(long k) const;
  /// The same into `out` (cleared first; no allocation once it has the room).
  void deliveries(long k, std::vector<Delivery>& out) const;
  /// The largest delay this link can add (how much history a caller keeps).
  long max_delay() const { return max_delay_; }
  /// True when step s is the first step of a freeze window (its payload is
  /// delivered again for the whole window).
  bool pinned(long s) const;

 private:
  struct Scheduled {
    BusFault fault;
    std::size_t index;  ///< position in the scenario, part of the seed
  };
  /// When the sample of step s arrives (s + delay), or nullopt when dropped.
  std::optional<long> arrival(long s) const;
  double t(long k) const { return static_cast<double>(k) * dt_; }
  std::uint64_t seed_;
  std::uint64_t link_id_;
  double dt_;
  std::vector<Scheduled> faults_;
  long max_delay_ = 0;
};

}  // namespace kairos
