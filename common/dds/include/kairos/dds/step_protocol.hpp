#pragma once
// The step protocol of docs/runtime.md, in one place and with no transport in
// it: how a process waits for the inputs of step k, repeats what was lost,
// rejoins after a partition and names who is missing when time runs out.
// The processes drive it with their inboxes (inbox.hpp) and their participant
// (ParticipantWaiter, process.hpp); the unit tests with fake inputs on a
// simulated clock (tests/test_step_protocol.cpp).
//
//   plant (LockstepClock)      publish clock(k), state(k); await cmd(k) of every
//                              agent, x0(k), u_a(k); every repeat_s without
//                              them publish clock(k), state(k) again
//   agent (PeerStep)           await state(k) [a repeated state(k-1): send
//                              status and cmd of k-1 again; the plant ahead:
//                              join at its step]; publish status(k); await the
//                              neighbours' status(k) and x0(k) [repeat status
//                              every repeat_s]; publish cmd(k)
//   leader, attacker           on every clock tick k (a repeated one too)
//     (follow_clock)           publish their step-k samples; stop on CLOCK_STOP
//
// Lockstep never waits on a dead peer: an input whose writer lost liveliness
// is ready (its link holds the last value), except a process the scenario
// restarts at this step, which is awaited up to the startup timeout. Real
// time never blocks on a peer: the agent waits at most half a step for its
// neighbours and the plant paces itself (PeriodClock).
#include <functional>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "kairos/dds/wait.hpp"

namespace kairos::dds {

/// What the protocol needs of one input (an Inbox, or a fake in the tests).
class StepInput {
 public:
  virtual ~StepInput() = default;
  /// Takes what the transport holds; true when the true sample of step k is here.
  virtual bool poll(long k) = 0;
  /// Step k can be decided: its sample is here, or no writer is alive.
  virtual bool ready(long k) = 0;
  /// Takes what the transport holds without deciding anything.
  virtual void drain() = 0;
  /// The newest step of a sample held (how far its writer is).
  virtual long newest_offered() const = 0;
  /// True (once) when the sample of the last resolved step came again.
  virtual bool take_repeat() = 0;
  /// Joining late: forget everything before step k.
  virtual void skip_to(long k) = 0;
  virtual bool writer_alive() const = 0;
};

struct StepTimeouts {
  double step_s = 10.0;     ///< --step-timeout: any later step
  double startup_s = 30.0;  ///< --startup-timeout: the first step, a resume, a scheduled restart
  double repeat_s = 0.1;    ///< lockstep: send again after this long without completion
  double warn_s = 2.0;      ///< log who is still missing after this long
};

/// The startup barrier: waits until `missing()` (what is not matched yet,
/// each named by who should provide it) is empty. Throws PeerTimeout
/// "<who> startup: no answer within T s from a, b" (or, on a stop,
/// "interrupted while waiting for peers").
void await_peers(StepWaiter& waiter, double timeout_s, const std::string& who,
                 const std::function<std::vector<std::string>()>& missing);

/// A writer's part of a start-up barrier's missing list: the names in
/// `expected` (participants, e.g. "kairos-plant") not among `matched` (the
/// participants whose readers the writer has matched, one entry per reader,
/// as DiscoveryObserver::name_of names them), each as "<name> (reader of
/// <topic>)"; then, when fewer than `others` matched readers have another
/// name (observers, e.g. the plant's --clock-readers), "<n> <others_are>
/// (readers of <topic>)". A matched count cannot give this: a recorder's
/// reader makes up the count without the plant's.
std::vector<std::string> readers_not_matched(const std::vector<std::string>& matched, const std::vector<std::string>& expected,
                                             const std::string& topic, int others = 0,
                                             const std::string& others_are = "other reader(s)");

/// A secure startup's participant renewal (docs/security.md). Fast DDS 2.9
/// can leave a pair of participants unmatched for good; a participant created
/// anew (a new GUID) authenticates afresh with every peer. A process that
/// may renew (every run process but the plant, whose peers renew instead)
/// waits `renew_after_s` at a time, and when peers are still missing it
/// creates its participant again, up to kMaxParticipantRenewals times and
/// as long as what is left of its --startup-timeout gives the new
/// participant at least as long again. (A peer that is merely late, as in a
/// container deployment, costs at most that many renewals: the participants
/// left behind stay, empty, until the process ends; participant.hpp.)
struct StartupWait {
  double wait_s = 0.0;           ///< how long to wait for the peers now
  bool renew_if_missing = false;  ///< when they are still missing then: renew (else: time out)
};
inline constexpr int kMaxParticipantRenewals = 3;
/// `elapsed_s` since the process started waiting (its first participant),
/// `renew_after_s` 0: never renew; `renewals` so far; `stagger_s` this
/// process's renewal_stagger_s, added to each wait.
StartupWait startup_wait(double elapsed_s, double timeout_s, double renew_after_s, int renewals, double stagger_s = 0.0);

/// Both sides of a stalled pair that renew at the same moment can stall
/// again (measured beside stress-ng: of 5 starts where both sides renewed
/// within 0.2 s of each other, 3 stalled again). So each process
/// renews later by its rank in the run (kairos-leader 1, kairos-attacker 2,
/// kairos-agent i 2 + i): 0.75 s per rank modulo 4. One side of a pair of
/// neighbours goes first, and the other then matches its new participant.
double renewal_stagger_s(int rank);

/// Thrown by a process's startup barrier when startup_wait said to renew:
/// the caller creates its participant again. A PeerTimeout to anyone else.
class ParticipantStalled : public PeerTimeout {
 public:
  using PeerTimeout::PeerTimeout;
};

/// The startup barrier of a process that may renew its participant: waits
/// for `missing()` to be empty as startup_wait(elapsed_s, timeout_s,
/// renew_after_s, renewals, stagger_s) plans; then throws ParticipantStalled
/// when the plan says renew, else await_peers's PeerTimeout, which names the
/// `renewals` so far.
void await_peers_renewing(StepWaiter& waiter, double elapsed_s, double timeout_s, double renew_after_s, int renewals,
                          double stagger_s, const std::string& who, const std::function<std::vector<std::string>()>& missing);

/// One input awaited at a step, named as the timeout message names it.
struct Awaited {
  StepInput* input = nullptr;
  std::string who;      ///< e.g. "kairos-agent 2 (cmd)"
  std::string process;  ///< the writer's process, as faults.events name it (kairos-agent-2)
};

/// The plant's side of lockstep.
class LockstepClock {
 public:
  LockstepClock(StepWaiter& waiter, StepTimeouts timeouts) : waiter_(waiter), timeouts_(timeouts) {}

  /// After clock(k) and state(k) went out: waits until every input is ready
  /// for step k; an input whose process is in `returning` (scheduled back at
  /// this step) must deliver its sample, and the wait is then bounded by the
  /// startup timeout. Every repeat_s without completion calls `resend`.
  /// false: a stop was requested. Throws PeerTimeout naming the step and
  /// every input still missing.
  bool await(long k, double t, const std::vector<Awaited>& inputs, const std::set<std::string>& returning,
             const std::function<void()>& resend);

  /// Times clock(k) and state(k) were sent again, over the run.
  long repeats() const { return repeats_; }

 private:
  StepWaiter& waiter_;
  StepTimeouts timeouts_;
  long repeats_ = 0;
};

/// One input of a peer, named by its topic.
struct PeerInput {
  StepInput* input = nullptr;
  std::string topic;
};

/// An agent's side of the protocol, lockstep or real time.
class PeerStep {
 public:
  /// `name` says who waits in the messages ("agent 3"); `own_state` is its
  /// state topic from the plant, `inputs` its neighbours and the leader.
  PeerStep(StepWaiter& waiter, StepTimeouts timeouts, bool realtime, double dt, std::string name, StepInput& own_state,
           std::vector<PeerInput> inputs);

  enum class StateWait {
    Here,        ///< state(k) is here
    Rejoined,    ///< lockstep: the plant was ahead without us; k moved to its step, every input skipped to it
    Interrupted  ///< a stop was requested
  };
  /// Waits for state(k), bounded by the startup timeout when `first` (step 0
  /// or a resume), else the step timeout. Lockstep: a repeated state(k-1)
  /// calls `resend_last` (this agent's status and cmd of k-1 again). Real
  /// time: k moves on to the newest state held. Throws PeerTimeout.
  StateWait await_state(long& k, bool first, const std::function<void()>& resend_last);

  enum class InputWait {
    Complete,    ///< every input is ready for step k
    PlantAhead,  ///< lockstep: the plant went on without us; skip this step
    Partial,     ///< real time: half a step passed; the links hold what is missing
    Interrupted
  };
  /// After status(k) went out: waits for step k on every input. Lockstep:
  /// bounded like await_state, sending status again every repeat_s
  /// (`resend_status`); throws PeerTimeout naming the missing topics.
  InputWait await_inputs(long k, bool first, const std::function<void()>& resend_status);

  /// Steps this agent missed because the plant went on without it.
  long steps_skipped() const { return steps_skipped_; }

 private:
  bool plant_ahead(long k);
  std::string missing(long k);

  StepWaiter& waiter_;
  StepTimeouts timeouts_;
  bool realtime_;
  double dt_;
  std::string name_;
  StepInput& state_;
  std::vector<PeerInput> inputs_;
  long steps_skipped_ = 0;
};

/// A tick of the plant's clock (kairos/clock) of this run.
struct ClockTick {
  long step = -1;
  double t = 0.0;
  bool stop = false;  ///< CLOCK_STOP: the run is over
};

/// Where a clock-driven process reads the plant's clock.
class ClockInput {
 public:
  virtual ~ClockInput() = default;
  /// The next tick of this run the transport holds; false when none.
  virtual bool take(ClockTick& tick) = 0;
};

enum class ClockEnd { Stopped, Finished, Interrupted };

/// The loop of a process driven by the plant's clock (the leader, the
/// attacker): every tick k (a repeated tick again: that is how a lockstep
/// step recovers a lost sample) calls on_tick(k, t_k), until the plant's stop
/// or the last step; after the last step `flush` lets the writers deliver and
/// the plant's stop is awaited, bounded. Throws PeerTimeout when no tick
/// comes within the startup timeout (first) or the step timeout.
ClockEnd follow_clock(StepWaiter& waiter, ClockInput& clock, StepTimeouts timeouts, long steps,
                      const std::function<void(long k, double t)>& on_tick, const std::function<void()>& flush);

/// Real time (the plant): periods of Ts on the steady clock. A period that
/// ends more than a period late is an overrun; the schedule then restarts
/// from now rather than catching up in a burst.
class PeriodClock {
 public:
  PeriodClock(const StepWaiter& waiter, double dt);
  /// The end of the current period.
  Clock::time_point deadline() const { return tick_ + period_; }
  /// On to the next period; counts an overrun.
  void next();
  long overruns() const { return overruns_; }

 private:
  const StepWaiter& waiter_;
  Clock::duration period_;
  Clock::time_point tick_;
  long overruns_ = 0;
};

}  // namespace kairos::dds
