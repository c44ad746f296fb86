// A steady-state step allocates nothing: the agent's control step (fixed
// critic, the paper's learning law, the certified off-policy learner between
// hand-over attempts) and the plant's RK4 step. The counter interposes the C
// allocator (tests/support/allocation_counter.hpp); run with
// KAIROS_ALLOCATION_TRACE=N to print where the first N allocations come from.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "kairos/agent/follower.hpp"
#include "kairos/deadline.hpp"
#include "kairos/dds/link.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/plant/plant.hpp"
#include "kairos/scenario.hpp"
#include "support/allocation_counter.hpp"
#include "support/synthetic_inputs.hpp"

using namespace kairos;
using kairos::testing::allocations_per_call;

namespace {

const std::string kScenarios = KAIROS_SOURCE_DIR "/deploy/scenarios/";

/// Allocations per step of follower 1 over `steps` steps after `warm_up_s`
/// seconds of the synthetic trajectory (the replay interval behind it).
double allocations_per_agent_step(const Scenario& s, double warm_up_s, int steps, bool expect_learning) {
  agent::FollowerController c(s, 0, design_deadline(s));
  long k = 0;
  for (; static_cast<double>(k) * s.time.dt <= warm_up_s; ++k) {
    const auto in = kairos::testing::inputs_at(s, static_cast<double>(k) * s.time.dt);
    c.step(k, static_cast<double>(k) * s.time.dt, in.x, in.nbs, in.leader);
  }
  EXPECT_EQ(c.learning(), expect_learning);
  // The inputs are made before counting; one set serves every counted step.
  const auto in = kairos::testing::inputs_at(s, static_cast<double>(k) * s.time.dt);
  double sum = 0.0;
  const double per_step = allocations_per_call(
      [&] {
        const auto& out = c.step(k, static_cast<double>(k) * s.time.dt, in.x, in.nbs, in.leader);
        sum += out.command.sum();
        ++k;
      },
      steps);
  EXPECT_TRUE(std::isfinite(sum));
  EXPECT_EQ(c.learning(), expect_learning) << "learning stopped while counted: the count is not of a learning step";
  return per_step;
}

}  // namespace

TEST(Allocations, TheCounterCountsAnAllocation) {
  // The oracle for the counter itself: a vector of 100 doubles is one allocation.
  const double per_call = allocations_per_call([] {
    std::vector<double> v(100, 1.0);
    volatile double x = v[50];
    (void)x;
  });
  EXPECT_GE(per_call, 1.0);
}

TEST(Allocations, AFixedCriticStepAllocatesNothing) {
  const Scenario s = load_scenario(kScenarios + "paper-baseline.yaml");
  EXPECT_EQ(allocations_per_agent_step(s, s.learning.replay.stop + 0.1, 200, false), 0.0);
}

TEST(Allocations, APaperLearningStepAllocatesNothing) {
  // The two-power update with the full replay stack (80 samples), every step.
  const Scenario s = load_scenario(kScenarios + "paper.yaml", kairos::testing::keep_learning());
  EXPECT_EQ(allocations_per_agent_step(s, s.learning.replay.stop + 0.1, 200, true), 0.0);
}

TEST(Allocations, ACertifiedLearnerStepBetweenAttemptsAllocatesNothing) {
  // paper-learned: windows are stored until replay.stop and a hand-over is
  // attempted every certification.period; the steps between attempts after
  // the replay interval must allocate nothing.
  const Scenario s = load_scenario(kScenarios + "paper-learned.yaml");
  const double period = s.learning.certification.period;
  const double attempt = period * std::ceil((s.learning.replay.stop + 0.05) / period);  // the first attempt after it
  const int between = static_cast<int>(std::llround(period / s.time.dt)) - 5;
  ASSERT_GT(between, 10);
  EXPECT_EQ(allocations_per_agent_step(s, attempt + 0.5 * s.time.dt, between, true), 0.0);
}

TEST(Allocations, APlantStepAllocatesNothing) {
  const Scenario s = load_scenario(kScenarios + "paper.yaml");
  plant::Plant p(s, 1.0);
  const std::vector<Vec> u(static_cast<std::size_t>(s.followers_count()), Vec::Constant(s.m, 0.5));
  p.step(u);
  EXPECT_EQ(allocations_per_call([&] { p.step(u); }), 0.0);
  EXPECT_TRUE(p.state(0).allFinite());
}

TEST(Allocations, AFaultFreeLinkStepAllocatesNothing) {
  // The receiving end of agent 2's status at agent 1 (the check, the held
  // sample, the link model, the accepted sample): offer and resolve per step.
  const Scenario s = load_scenario(kScenarios + "paper-baseline.yaml");
  dds::LinkReceiver<msg::Status> link("status/2", LinkModel(s.faults, BusTopic::Status, 2, 1, s.time.dt),
                                      [&s](const msg::Status& m) { return dds::check_status(m, s, 1, 2); }, s);
  NeighbourStatus st{2, SmallVec::Constant(s.n, 0.5), SmallVec::Ones(s.m), SmallVec::Ones(s.m), SmallVec::Zero(s.m)};
  msg::Status m;
  long k = 0;
  auto one_step = [&] {
    st.shifted_state(0) = 0.001 * static_cast<double>(k);
    dds::to_message(st, 1, k, static_cast<double>(k) * s.time.dt, m);
    link.offer(m);
    ASSERT_TRUE(link.resolve(k));
    ++k;
  };
  for (int i = 0; i < 20; ++i) one_step();
  EXPECT_EQ(allocations_per_call(one_step, 200), 0.0);
  EXPECT_EQ(link.counters().accepted, 220);
  EXPECT_EQ(link.counters().total_rejected(), 0);
  EXPECT_DOUBLE_EQ(link.latest()->shifted_state()[0], 0.001 * 219);
}
