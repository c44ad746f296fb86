// Which steps the leader publishes on a clock tick (leader::steps_to_publish).
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "kairos/leader/leader.hpp"

namespace {

using kairos::leader::steps_to_publish;

// Feeds the ticks to steps_to_publish as kairos-leader does; returns, per
// step, the tick it was published on (-1: never), failing on a step sent twice.
std::vector<long> published_on(const std::vector<long>& ticks, long steps, bool ahead) {
  std::vector<long> on(static_cast<std::size_t>(steps + 1), -1);
  long published = -1;
  for (long k : ticks) {
    const auto [first, last] = steps_to_publish(k, published, steps, ahead);
    for (long j = first; j <= last; ++j) {
      EXPECT_GT(j, published) << "step " << j << " again on tick " << k;
      EXPECT_EQ(on[static_cast<std::size_t>(j)], -1) << "step " << j << " twice";
      on[static_cast<std::size_t>(j)] = k;
      published = j;
    }
  }
  return on;
}

std::vector<long> ticks(long from, long to) {
  std::vector<long> t;
  for (long k = from; k <= to; ++k) t.push_back(k);
  return t;
}

}  // namespace

TEST(LeaderPublication, LockstepAnswersEachTickWithItsOwnStepAndARepeatAgain) {
  EXPECT_EQ(steps_to_publish(7, 6, 100, false).first, 7);
  EXPECT_EQ(steps_to_publish(7, 6, 100, false).last, 7);
  // The step protocol's recovery repeats a tick: the same step goes out again.
  EXPECT_EQ(steps_to_publish(7, 7, 100, false).first, 7);
  EXPECT_EQ(steps_to_publish(7, 7, 100, false).last, 7);
}

TEST(LeaderPublication, RealTimeSendsEveryStepOnceAPeriodAhead) {
  const long steps = 50;
  const auto on = published_on(ticks(0, steps), steps, true);
  EXPECT_EQ(on[0], 0);  // the first tick sends its own step too
  for (long j = 1; j <= steps; ++j) EXPECT_EQ(on[static_cast<std::size_t>(j)], j - 1) << "step " << j;
}

TEST(LeaderPublication, RealTimeNeverGoesBeyondTheLastStepNorRepeats) {
  const auto last = steps_to_publish(50, 50, 50, true);
  EXPECT_GT(last.first, last.last);  // the last tick: nothing left
  const auto repeat = steps_to_publish(20, 21, 50, true);
  EXPECT_GT(repeat.first, repeat.last);  // a tick heard again: x0(21) went out already
}

TEST(LeaderPublication, RealTimeJoiningLateStartsAtTheTickItHears) {
  // A leader renewed mid-run (or started late) first hears tick 30.
  const long steps = 40;
  std::vector<long> t = ticks(30, steps);
  const auto on = published_on(t, steps, true);
  for (long j = 0; j < 30; ++j) EXPECT_EQ(on[static_cast<std::size_t>(j)], -1) << "step " << j << " is past";
  EXPECT_EQ(on[30], 30);
  EXPECT_EQ(on[31], 30);
  EXPECT_EQ(on[40], 39);
}

TEST(LeaderPublication, RealTimeAStalledLeaderSendsTheStepsItMissedOnce) {
  // Ticks 31 and 32 came while the leader was stalled: on tick 33 it sends
  // 32 (missed, late), 33 (late) and 34 (a period ahead).
  const auto skip = steps_to_publish(33, 31, 40, true);
  EXPECT_EQ(skip.first, 32);
  EXPECT_EQ(skip.last, 34);
  std::vector<long> t = ticks(0, 40);
  t.erase(t.begin() + 10, t.begin() + 14);  // ticks 10..13 unheard
  const auto on = published_on(t, 40, true);
  for (long j = 0; j <= 40; ++j) EXPECT_NE(on[static_cast<std::size_t>(j)], -1) << "step " << j << " never sent";
  for (long j = 11; j <= 15; ++j) EXPECT_EQ(on[static_cast<std::size_t>(j)], 14) << "step " << j;
  EXPECT_EQ(on[10], 9);
}

namespace {

using kairos::leader::awaited_readers;
using kairos::leader::kJoiningGraceS;

TEST(LeaderStartup, AwaitsThePlantAndEveryPinnedAgentUnlessJoining) {
  const std::vector<std::string> readers{"kairos-plant", "kairos-agent-1", "kairos-agent-4"};
  const auto nobody = [](const std::string&) { return false; };
  // A first start awaits everyone, present or not, however long it waits.
  EXPECT_EQ(awaited_readers(readers, false, 100.0, nobody), readers);
  // Joining: everyone through the grace, so discovery has time to find them.
  EXPECT_EQ(awaited_readers(readers, true, 0.5 * kJoiningGraceS, nobody), readers);
  // Then the plant and the agents on the bus only.
  const auto only_4 = [](const std::string& n) { return n == "kairos-agent-4"; };
  EXPECT_EQ(awaited_readers(readers, true, kJoiningGraceS, only_4), (std::vector<std::string>{"kairos-plant", "kairos-agent-4"}));
  EXPECT_EQ(awaited_readers(readers, true, kJoiningGraceS, nobody), std::vector<std::string>{"kairos-plant"});  // the plant always
}

}  // namespace
