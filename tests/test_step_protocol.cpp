// The step protocol (kairos/dds/step_protocol.hpp) driven by fake inputs on a
// simulated clock: no DDS, no real waiting (but for finished_within, at the end). Each case is one the integration
// tests cover with processes (lost sample, repeat, partition and rejoin,
// dead writer, scheduled restart, timeout naming the missing peer).
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <future>
#include <map>
#include <memory>
#include <set>
#include <stdexcept>
#include <thread>

#include "kairos/dds/step_protocol.hpp"

namespace kairos::dds {
namespace {

using namespace std::chrono_literals;

// Virtual time: every wait advances it by 1 ms until the condition holds or
// the deadline passes; `on_tick` lets a test make things happen meanwhile.
class FakeWaiter final : public StepWaiter {
 public:
  Clock::time_point now() const override { return now_; }
  bool wait_until(const std::function<bool()>& ready, Clock::time_point deadline) override {
    for (;;) {
      if (ready()) return true;
      if (stop_) return false;
      if (now_ >= deadline) return ready();
      now_ += 1ms;
      if (stop_at_ && now_ >= *stop_at_) stop_ = true;
    }
  }
  bool stop_requested() const override { return stop_; }

  double elapsed_s() const { return std::chrono::duration<double>(now_ - start_).count(); }
  void advance(Clock::duration d) { now_ += d; }
  std::optional<Clock::time_point> stop_at_;

 private:
  Clock::time_point start_ = Clock::time_point{} + 1h;
  Clock::time_point now_ = start_;
  bool stop_ = false;
};

// Samples arrive at scheduled (virtual) times; the writer may be dead.
class FakeInput final : public StepInput {
 public:
  explicit FakeInput(const FakeWaiter& w) : w_(w) {}
  void arrives(long step, double at_s) { schedule_.emplace(w_.now() + std::chrono::microseconds(std::lround(at_s * 1e6)), step); }
  void here_now(long step) { here_.insert(step); }

  bool poll(long k) override {
    drain();
    return here_.count(k) > 0;
  }
  bool ready(long k) override { return poll(k) || !alive; }
  void drain() override {
    while (!schedule_.empty() && schedule_.begin()->first <= w_.now()) {
      here_.insert(schedule_.begin()->second);
      schedule_.erase(schedule_.begin());
    }
  }
  long newest_offered() const override { return here_.empty() ? -1 : *here_.rbegin(); }
  bool take_repeat() override { return std::exchange(repeat, false); }
  void skip_to(long k) override {
    skipped_to = k;
    here_.erase(here_.begin(), here_.lower_bound(k));
  }
  bool writer_alive() const override { return alive; }

  bool alive = true;
  bool repeat = false;
  long skipped_to = -1;

 private:
  const FakeWaiter& w_;
  std::multimap<Clock::time_point, long> schedule_;
  std::set<long> here_;
};

StepTimeouts timeouts() {
  StepTimeouts t;
  t.step_s = 10.0;
  t.startup_s = 30.0;
  return t;
}

std::string timeout_message(const std::function<void()>& f) {
  try {
    f();
  } catch (const PeerTimeout& e) {
    return e.what();
  }
  return "(no PeerTimeout)";
}

// ---------------------------------------------------------------- the plant

struct PlantSide : ::testing::Test {
  FakeWaiter w;
  FakeInput a{w}, b{w}, leader{w};
  std::vector<Awaited> inputs{{&a, "kairos-agent 1 (cmd)", "kairos-agent-1"},
                              {&b, "kairos-agent 2 (cmd)", "kairos-agent-2"},
                              {&leader, "kairos-leader (state)", "kairos-leader"}};
  LockstepClock clock{w, timeouts()};
  int resent = 0;
  std::function<void()> resend = [this] { ++resent; };
};

TEST_F(PlantSide, StepCompletesWhenEveryInputIsHere) {
  a.arrives(3, 0.005), b.arrives(3, 0.020), leader.arrives(3, 0.001);
  EXPECT_TRUE(clock.await(3, 0.03, inputs, {}, resend));
  EXPECT_NEAR(w.elapsed_s(), 0.020, 1e-9);  // done at the last arrival, not later
  EXPECT_EQ(resent, 0);
  EXPECT_EQ(clock.repeats(), 0);
}

TEST_F(PlantSide, ALostSampleIsRecoveredBySendingTheStepAgain) {
  a.here_now(3), leader.here_now(3);
  // Agent 2 lost state(3); it answers the second repeat of the step.
  resend = [this] {
    if (++resent == 2) b.arrives(3, 0.002);
  };
  EXPECT_TRUE(clock.await(3, 0.03, inputs, {}, resend));
  EXPECT_EQ(resent, 2);
  EXPECT_EQ(clock.repeats(), 2);
  EXPECT_NEAR(w.elapsed_s(), 0.202, 1e-9);  // one repeat every 0.1 s
}

TEST_F(PlantSide, ADeadWriterIsNotWaitedFor) {
  a.here_now(3), leader.here_now(3);
  b.alive = false;
  EXPECT_TRUE(clock.await(3, 0.03, inputs, {}, resend));
  EXPECT_EQ(w.elapsed_s(), 0.0);
  EXPECT_EQ(resent, 0);
}

TEST_F(PlantSide, AProcessScheduledBackAtThisStepIsAwaitedUpToTheStartupTimeout) {
  a.here_now(3), leader.here_now(3);
  b.alive = false;      // killed; the scenario restarts it at this step
  b.arrives(3, 15.0);   // later than the step timeout, within the startup timeout
  EXPECT_TRUE(clock.await(3, 0.03, inputs, {"kairos-agent-2"}, resend));
  EXPECT_NEAR(w.elapsed_s(), 15.0, 1e-9);
}

TEST_F(PlantSide, TheTimeoutNamesTheStepAndEveryMissingInput) {
  a.here_now(7);
  const auto what = timeout_message([&] { clock.await(7, 0.07, inputs, {}, resend); });
  EXPECT_EQ(what, "step 7 (t = 0.07 s): no message within 10 s from kairos-agent 2 (cmd), kairos-leader (state)");
  EXPECT_NEAR(w.elapsed_s(), 10.0, 0.001);
  EXPECT_GE(clock.repeats(), 98);  // it kept asking again meanwhile
}

TEST_F(PlantSide, AScheduledRestartThatNeverComesTimesOutAfterTheStartupTimeout) {
  a.here_now(3), leader.here_now(3);
  b.alive = false;
  const auto what = timeout_message([&] { clock.await(3, 0.03, inputs, {"kairos-agent-2"}, resend); });
  EXPECT_EQ(what, "step 3 (t = 0.03 s): no message within 30 s from kairos-agent 2 (cmd)");
}

TEST_F(PlantSide, AStopEndsTheWaitWithoutAnError) {
  w.stop_at_ = w.now() + 50ms;
  EXPECT_FALSE(clock.await(3, 0.03, inputs, {}, resend));
  EXPECT_LT(w.elapsed_s(), 0.1);
}

// ---------------------------------------------------------------- an agent

struct AgentSide : ::testing::Test {
  FakeWaiter w;
  FakeInput state{w}, n2{w}, leader{w};
  PeerStep lockstep{w, timeouts(), false, 0.01, "agent 3", state,
                    {{&n2, "kairos/agent/2/status"}, {&leader, "kairos/leader/state"}}};
  PeerStep realtime{w, timeouts(), true, 0.01, "agent 3", state,
                    {{&n2, "kairos/agent/2/status"}, {&leader, "kairos/leader/state"}}};
  int resent = 0;
  std::function<void()> resend = [this] { ++resent; };
};

TEST_F(AgentSide, StateHere) {
  state.arrives(5, 0.003);
  long k = 5;
  EXPECT_EQ(lockstep.await_state(k, false, resend), PeerStep::StateWait::Here);
  EXPECT_EQ(k, 5);
  EXPECT_EQ(resent, 0);
}

TEST_F(AgentSide, ThePlantAheadWithoutUsMeansJoinAtItsStep) {
  state.here_now(12);  // a partition: the plant went on from step 10 without this agent
  long k = 10;
  EXPECT_EQ(lockstep.await_state(k, false, resend), PeerStep::StateWait::Rejoined);
  EXPECT_EQ(k, 12);
  EXPECT_EQ(state.skipped_to, 12);
  EXPECT_EQ(n2.skipped_to, 12);
  EXPECT_EQ(leader.skipped_to, 12);
  EXPECT_EQ(lockstep.steps_skipped(), 2);
}

TEST_F(AgentSide, ARepeatedStateSendsTheLastStepAgain) {
  state.repeat = true;  // the plant sent state(4) again: it lost status or cmd of step 4
  state.arrives(5, 0.05);
  long k = 5;
  EXPECT_EQ(lockstep.await_state(k, false, resend), PeerStep::StateWait::Here);
  EXPECT_EQ(resent, 1);
}

TEST_F(AgentSide, NoStateTimesOutNamingThePlant) {
  long k = 5;
  EXPECT_EQ(timeout_message([&] { lockstep.await_state(k, false, resend); }),
            "agent 3, step 5: no state from kairos-plant within 10 s");
  EXPECT_NEAR(w.elapsed_s(), 10.0, 0.001);
  state.alive = false;
  EXPECT_EQ(timeout_message([&] { lockstep.await_state(k, true, resend); }),
            "agent 3, step 5: no state from kairos-plant within 30 s (its writer lost liveliness)");
  EXPECT_NEAR(w.elapsed_s(), 40.0, 0.002);  // the first step (or a resume) waits the startup timeout
}

TEST_F(AgentSide, RealTimeMovesOnToTheNewestState) {
  for (long j = 4; j <= 9; ++j) state.here_now(j);
  long k = 4;
  EXPECT_EQ(realtime.await_state(k, false, resend), PeerStep::StateWait::Here);
  EXPECT_EQ(k, 9);
}

TEST_F(AgentSide, LockstepRepeatsItsStatusUntilTheNeighboursAnswer) {
  state.here_now(5), leader.here_now(5);
  n2.arrives(5, 0.35);
  EXPECT_EQ(lockstep.await_inputs(5, false, resend), PeerStep::InputWait::Complete);
  EXPECT_EQ(resent, 3);  // at 0.1, 0.2 and 0.3 s
}

TEST_F(AgentSide, ADeadNeighbourIsNotWaitedFor) {
  state.here_now(5), leader.here_now(5);
  n2.alive = false;
  EXPECT_EQ(lockstep.await_inputs(5, false, resend), PeerStep::InputWait::Complete);
  EXPECT_EQ(w.elapsed_s(), 0.0);
}

TEST_F(AgentSide, MissingInputsTimeOutNamingTheirTopics) {
  state.here_now(5), leader.here_now(5);
  EXPECT_EQ(timeout_message([&] { lockstep.await_inputs(5, false, resend); }),
            "agent 3, step 5: nothing within 10 s on kairos/agent/2/status");
}

TEST_F(AgentSide, ThePlantGoingOnEndsTheWaitForNeighbours) {
  state.here_now(5), leader.here_now(5);
  state.arrives(6, 0.25);  // the plant decided step 5 without us
  EXPECT_EQ(lockstep.await_inputs(5, false, resend), PeerStep::InputWait::PlantAhead);
  EXPECT_NEAR(w.elapsed_s(), 0.25, 1e-9);
}

TEST_F(AgentSide, RealTimeWaitsAtMostHalfAStepAndNeverRepeats) {
  state.here_now(5), leader.here_now(5);
  EXPECT_EQ(realtime.await_inputs(5, false, resend), PeerStep::InputWait::Partial);
  EXPECT_NEAR(w.elapsed_s(), 0.005, 1e-9);
  EXPECT_EQ(resent, 0);
}

// ---------------------------------------------------- the leader, the attacker

class FakeClock final : public ClockInput {
 public:
  std::vector<ClockTick> ticks;
  bool take(ClockTick& t) override {
    if (next_ >= ticks.size()) return false;
    t = ticks[next_++];
    return true;
  }

 private:
  std::size_t next_ = 0;
};

TEST(ClockDriven, AStopInTheSameBatchAsTheTicksEndsTheRunWithoutAnsweringThem) {
  FakeWaiter w;
  FakeClock clock;
  clock.ticks = {{0, 0.0, false}, {1, 0.01, false}, {1, 0.01, false}, {0, 0.0, false}, {2, 0.02, false}, {2, 0.02, true}};
  std::vector<long> seen;
  int flushed = 0;
  const auto end = follow_clock(w, clock, timeouts(), 2, [&](long k, double) { seen.push_back(k); }, [&] { ++flushed; });
  EXPECT_EQ(end, ClockEnd::Stopped);
  EXPECT_TRUE(seen.empty());
  EXPECT_EQ(flushed, 0);
}

// A clock input that hands out one tick per call of take() after the
// previous one returned false, like a reader that gets one sample per wait.
class TrickleClock final : public ClockInput {
 public:
  std::vector<ClockTick> ticks;
  bool take(ClockTick& t) override {
    if (gave_ || next_ >= ticks.size()) {
      gave_ = false;
      return false;
    }
    t = ticks[next_++];
    gave_ = true;
    return true;
  }

 private:
  std::size_t next_ = 0;
  bool gave_ = false;
};

TEST(ClockDriven, RepeatsAreAnsweredOlderTicksIgnoredAndTheLastStepFlushes) {
  FakeWaiter w;
  TrickleClock clock;
  clock.ticks = {{0, 0.0, false}, {1, 0.01, false}, {1, 0.01, false}, {0, 0.0, false}, {2, 0.02, false}, {2, 0.02, true}};
  std::vector<long> seen;
  int flushed = 0;
  const auto end = follow_clock(w, clock, timeouts(), 2, [&](long k, double) { seen.push_back(k); }, [&] { ++flushed; });
  EXPECT_EQ(end, ClockEnd::Finished);
  EXPECT_EQ(seen, (std::vector<long>{0, 1, 1, 2}));  // the stale tick 0 is not answered
  EXPECT_EQ(flushed, 1);
}

TEST(ClockDriven, NoTickTimesOutNamingThePlant) {
  FakeWaiter w;
  TrickleClock clock;
  clock.ticks = {{0, 0.0, false}};
  EXPECT_EQ(timeout_message([&] { follow_clock(w, clock, timeouts(), 5, [](long, double) {}, [] {}); }),
            "no clock tick from kairos-plant after step 0 within 10 s");
  EXPECT_NEAR(w.elapsed_s(), 10.0, 0.002);
}

TEST(Startup, TheBarrierNamesWhatIsStillMissing) {
  FakeWaiter w;
  FakeInput plant(w);
  plant.arrives(0, 1.0);
  auto missing = [&] {
    std::vector<std::string> m;
    if (!plant.poll(0)) m.push_back("kairos-plant (writer of kairos/plant/state/3)");
    m.push_back("kairos-leader (writer of kairos/leader/state)");
    return m;
  };
  EXPECT_EQ(timeout_message([&] { await_peers(w, 30.0, "agent 3", missing); }),
            "agent 3 startup: no answer within 30 s from kairos-leader (writer of kairos/leader/state)");
  EXPECT_NO_THROW(await_peers(w, 30.0, "agent 3", [] { return std::vector<std::string>{}; }));
}

// A secure startup renews its participant every renew_after s while the
// timeout leaves the new one as long again; the last one gets the rest.
TEST(Startup, ARenewalLeavesTheNewParticipantAsLongAgain) {
  // --startup-timeout 15, renew after 6: one renewal (at 6 s), then 9 s.
  StartupWait w = startup_wait(0.0, 15.0, 6.0, 0);
  EXPECT_DOUBLE_EQ(w.wait_s, 6.0);
  EXPECT_TRUE(w.renew_if_missing);
  w = startup_wait(6.2, 15.0, 6.0, 1);
  EXPECT_DOUBLE_EQ(w.wait_s, 8.8);
  EXPECT_FALSE(w.renew_if_missing);
  // Exactly twice renew_after left: still a renewal.
  EXPECT_TRUE(startup_wait(3.0, 15.0, 6.0, 0).renew_if_missing);
  // --startup-timeout 88 (a container deployment): at most 3 renewals (6, 12, 18 s), then the 70 s left.
  int renewals = 0;
  double t = 0.0;
  for (w = startup_wait(t, 88.0, 6.0, 0); w.renew_if_missing; w = startup_wait(t, 88.0, 6.0, renewals)) t += w.wait_s, ++renewals;
  EXPECT_EQ(renewals, kMaxParticipantRenewals);
  EXPECT_DOUBLE_EQ(t, 18.0);
  EXPECT_DOUBLE_EQ(t + w.wait_s, 88.0);  // never past the timeout
  // 0: never renew; past the timeout: nothing left to wait.
  w = startup_wait(0.0, 15.0, 0.0, 0);
  EXPECT_DOUBLE_EQ(w.wait_s, 15.0);
  EXPECT_FALSE(w.renew_if_missing);
  w = startup_wait(20.0, 15.0, 6.0, 0);
  EXPECT_DOUBLE_EQ(w.wait_s, 0.0);
  EXPECT_FALSE(w.renew_if_missing);
  // Staggered (agent 4 of a run: rank 6, 1.5 s later): renews at 6.5 s, leaving 8.5 >= 5.
  EXPECT_DOUBLE_EQ(renewal_stagger_s(6), 1.5);
  w = startup_wait(0.0, 15.0, 5.0, 0, renewal_stagger_s(6));
  EXPECT_DOUBLE_EQ(w.wait_s, 6.5);
  EXPECT_TRUE(w.renew_if_missing);
  EXPECT_FALSE(startup_wait(6.5, 15.0, 5.0, 1, renewal_stagger_s(6)).renew_if_missing);  // 8.5 - 6.5 < 5
}

// Neighbours in the run's order never renew at the same moment.
TEST(Startup, NeighbouringRanksRenewAtDifferentTimes) {
  for (int rank = 1; rank < 70; ++rank) {
    EXPECT_NE(renewal_stagger_s(rank), renewal_stagger_s(rank + 1)) << rank;
    EXPECT_GE(renewal_stagger_s(rank), 0.0);
    EXPECT_LE(renewal_stagger_s(rank), 2.25);
  }
  EXPECT_DOUBLE_EQ(renewal_stagger_s(1), 0.75);  // the leader
  EXPECT_DOUBLE_EQ(renewal_stagger_s(3), 2.25);  // agent 1
}

TEST(Startup, AStalledBarrierAsksForANewParticipantThenTimesOutNamingTheRenewals) {
  FakeWaiter w;
  auto leader = [] { return std::vector<std::string>{"kairos-leader (writer of kairos/leader/state)"}; };
  // First participant: 6 s, then a renewal.
  EXPECT_THROW(await_peers_renewing(w, 0.0, 15.0, 6.0, 0, 0.0, "agent 3", leader), ParticipantStalled);
  EXPECT_NEAR(w.elapsed_s(), 6.0, 0.002);
  // The second one gets the 9 s left and then times out for good, saying so.
  try {
    await_peers_renewing(w, 6.0, 15.0, 6.0, 1, 0.0, "agent 3", leader);
    ADD_FAILURE() << "no timeout";
  } catch (const ParticipantStalled&) {
    ADD_FAILURE() << "a second renewal would leave the third participant 3 s";
  } catch (const PeerTimeout& e) {
    EXPECT_STREQ(e.what(), "agent 3 startup: no answer within 9 s from kairos-leader (writer of kairos/leader/state) "
                           "(after 1 participant renewal(s), 15 s in all)");
  }
  EXPECT_NEAR(w.elapsed_s(), 15.0, 0.002);
  // Renewal off (an open bus): the whole timeout, the plain message.
  FakeWaiter open;
  EXPECT_EQ(timeout_message([&] { await_peers_renewing(open, 0.0, 15.0, 0.0, 0, 0.0, "agent 3", leader); }),
            "agent 3 startup: no answer within 15 s from kairos-leader (writer of kairos/leader/state)");
  // Peers that arrive in time: no renewal.
  FakeWaiter quick;
  FakeInput plant(quick);
  plant.arrives(0, 4.0);
  EXPECT_NO_THROW(await_peers_renewing(quick, 0.0, 15.0, 6.0, 0, 0.0, "agent 3", [&] {
    return plant.poll(0) ? std::vector<std::string>{} : std::vector<std::string>{"kairos-plant"};
  }));
  EXPECT_NEAR(quick.elapsed_s(), 4.0, 0.03);
}

TEST(RealTime, APeriodOverrunRestartsTheScheduleInsteadOfCatchingUp) {
  FakeWaiter w;
  PeriodClock period(w, 0.01);
  const auto start = w.now();
  EXPECT_EQ(period.deadline(), start + 10ms);
  w.advance(9ms);
  period.next();
  EXPECT_EQ(period.deadline(), start + 20ms);  // on schedule
  EXPECT_EQ(period.overruns(), 0);
  w.advance(25ms);  // now start + 34 ms: more than a period past the tick at 10 ms
  period.next();
  EXPECT_EQ(period.overruns(), 1);
  EXPECT_EQ(period.deadline(), w.now() + 10ms);
}

// The bound on a teardown Fast DDS can deadlock (~Participant): a work that
// never ends is given up after its budget, a quick one is waited for, and
// what it throws comes back.
TEST(FinishedWithin, AWorkThatNeverEndsIsGivenUpAfterItsBudget) {
  auto never = std::make_shared<std::promise<void>>();  // never set: the thread stays blocked, detached
  const auto start = Clock::now();
  EXPECT_FALSE(finished_within(100ms, [never] { never->get_future().wait(); }));
  const auto waited = Clock::now() - start;
  EXPECT_GE(waited, 100ms);
  EXPECT_LT(waited, 5s);
}

TEST(FinishedWithin, AQuickWorkIsWaitedForAndItsErrorPassedOn) {
  auto ran = std::make_shared<std::atomic<bool>>(false);
  EXPECT_TRUE(finished_within(10s, [ran] {
    std::this_thread::sleep_for(20ms);
    *ran = true;
  }));
  EXPECT_TRUE(*ran);
  EXPECT_THROW(finished_within(10s, [] { throw std::runtime_error("deletion failed"); }), std::runtime_error);
}

}  // namespace
}  // namespace kairos::dds

// Every start-up barrier names the readers a writer must reach: a
// recorder's reader makes up the count of three but not the plant.
TEST(StartupBarrier, ReadersAreMatchedByNameNotByCount) {
  using kairos::dds::readers_not_matched;
  const std::vector<std::string> expected{"kairos-plant", "kairos-agent-1", "kairos-agent-4"};
  EXPECT_EQ(readers_not_matched({"kairos-record", "kairos-agent-4", "kairos-agent-1"}, expected, "kairos/leader/state"),
            (std::vector<std::string>{"kairos-plant (reader of kairos/leader/state)"}));
  EXPECT_TRUE(readers_not_matched({"kairos-agent-1", "", "kairos-plant", "kairos-agent-4"}, expected, "t").empty());
  EXPECT_EQ(readers_not_matched({"", "kairos-plant"}, expected, "t"),
            (std::vector<std::string>{"kairos-agent-1 (reader of t)", "kairos-agent-4 (reader of t)"}));
  EXPECT_EQ(readers_not_matched({}, {"kairos-plant"}, "kairos/attack/2").size(), 1u);
}

// The plant's clock: the leader and the attacker by name, and --clock-readers
// observers of any other name on top (a recorder stands in for neither).
TEST(StartupBarrier, ObserversCountOnlyBesideTheNamedReaders) {
  using kairos::dds::readers_not_matched;
  const std::vector<std::string> named{"kairos-leader", "kairos-attacker"};
  EXPECT_EQ(readers_not_matched({"kairos-record", "kairos-attacker"}, named, "kairos/clock", 1, "observer(s)"),
            (std::vector<std::string>{"kairos-leader (reader of kairos/clock)"}));
  EXPECT_EQ(readers_not_matched({"kairos-leader", "kairos-attacker"}, named, "kairos/clock", 1, "observer(s)"),
            (std::vector<std::string>{"1 observer(s) (readers of kairos/clock)"}));
  EXPECT_EQ(readers_not_matched({"kairos-leader"}, {"kairos-leader"}, "c", 2),
            (std::vector<std::string>{"2 other reader(s) (readers of c)"}));
  EXPECT_TRUE(readers_not_matched({"kairos-record", "kairos-leader", "kairos-attacker", ""}, named, "c", 2).empty());
  EXPECT_TRUE(readers_not_matched({"kairos-leader", "kairos-attacker"}, named, "c").empty());
}
