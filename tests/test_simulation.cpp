// kairos-sim's engine on the paper scenario: the baseline meets its deadline
// at every scaling, the literal configuration runs to the end and says what
// happened, runs are deterministic.
#include <gtest/gtest.h>

#include <cmath>

#include "kairos/graph.hpp"
#include "kairos/sim/simulation.hpp"
#include "kairos/summary.hpp"
#include "kairos/agent/report.hpp"

using namespace kairos;

namespace {
const std::string kPaper = KAIROS_SOURCE_DIR "/deploy/scenarios/paper.yaml";
const std::string kBaseline = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml";

struct Run {
  std::vector<StepRecord> records;
  nlohmann::json summary;
};

Run run(const Scenario& s, double scale) {
  sim::Simulation sim(s, scale);
  RunStatistics stats(s, sim.design().lambda_x);
  Run r;
  sim.run([&](StepRecord& rec) {
    stats.add(rec);
    r.records.push_back(rec);
  });
  std::vector<nlohmann::json> reports;
  for (const auto& a : sim.controllers()) reports.push_back(agent::agent_report(s, a));
  r.summary = build_summary(s, scale, sim.design(), stats, reports, 0.0);
  return r;
}

double stacked_chi_norm(const StepRecord& r) {
  double s = 0;
  for (const auto& f : r.followers) s += f.chi.squaredNorm();
  return std::sqrt(s);
}
}  // namespace

TEST(Simulation, InitialChiFollowsFromTheInitialConditionsAndGraph) {
  const Scenario s = load_scenario(kBaseline, {parse_override("time.horizon=0.01")});
  for (double scale : {0.5, 1.0, 2.5}) {
    const auto r = run(s, scale);
    Vec e(4 * s.n);
    for (int i = 0; i < 4; ++i)
      e.segment(i * s.n, s.n) = s.scaled_initial_state(i, scale) - s.leader.x0 - s.followers[i].offset;
    const double expected = stacked_coordination_error(s.graph, e, s.n).norm();
    EXPECT_NEAR(stacked_chi_norm(r.records.front()), expected, 1e-12 * expected);
    EXPECT_NEAR(r.summary["chi_norm_initial"].get<double>(), expected, 1e-12 * expected);
  }
  // chi(0) is linear in the scale.
  EXPECT_NEAR(run(s, 2.5).summary["chi_norm_initial"].get<double>(),
              2.5 * run(s, 1.0).summary["chi_norm_initial"].get<double>(), 1e-9);
}

class BaselineSweep : public ::testing::TestWithParam<double> {};

TEST_P(BaselineSweep, MeetsTheDeadlineWithinTheBoundThroughTheAttack) {
  const Scenario s = load_scenario(kBaseline);
  ASSERT_LE(s.deadline.t_p, 25.0);
  ASSERT_LE(s.deadline.residual_radius, 1.0);
  ASSERT_FALSE(s.attacks.empty());
  const auto r = run(s, GetParam());
  const auto& j = r.summary;
  EXPECT_TRUE(j["deadline_met"].get<bool>()) << j.dump(2);
  EXPECT_TRUE(j["command_bound_held"].get<bool>());
  EXPECT_LT(j["max_abs_u"].get<double>(), 40.0);
  EXPECT_EQ(j["nonfinite_values"].get<long>(), 0);
  EXPECT_FALSE(j["learning"].get<bool>());
  // Through the attack (on from 8 s) and to the end: ||chi|| stays inside the radius after entry.
  const double entry = j["entry_time_s"].get<double>();
  for (const auto& rec : r.records) {
    if (rec.t >= entry) {
      ASSERT_LE(stacked_chi_norm(rec), s.deadline.residual_radius) << "t = " << rec.t;
    }
  }
  // Every command strictly inside the bound, every step.
  for (const auto& rec : r.records)
    for (const auto& f : rec.followers) ASSERT_LT(f.command.cwiseAbs().maxCoeff(), 40.0);
  // With learning off the weights never move.
  for (const auto& a : j["agents"]) EXPECT_EQ(a["weights_initial"], a["weights_final"]);
}

INSTANTIATE_TEST_SUITE_P(FiveScalings, BaselineSweep, ::testing::Values(0.5, 1.0, 1.5, 2.0, 2.5));

class PaperLiteral : public ::testing::TestWithParam<double> {};

TEST_P(PaperLiteral, RunsToTheEndAndReportsHonestly) {
  const Scenario s = load_scenario(kPaper);
  const auto r = run(s, GetParam());
  const auto& j = r.summary;
  EXPECT_EQ(r.records.size(), static_cast<std::size_t>(s.time.steps() + 1));
  EXPECT_EQ(j["nonfinite_values"].get<long>(), 0);
  EXPECT_TRUE(j["learning"].get<bool>());
  EXPECT_TRUE(j["command_bound_held"].get<bool>());
  for (const auto& rec : r.records)
    for (const auto& f : rec.followers) ASSERT_TRUE(f.x.allFinite() && f.weights.allFinite() && f.command.allFinite());
  // The verdict agrees with the per-agent health records.
  bool healthy = true;
  for (const auto& a : j["agents"]) {
    healthy = healthy && a["critic_health"] == "healthy";
    if (a["critic_health"] != "healthy") {
      EXPECT_FALSE(a["critic_health"]["reason"].get<std::string>().empty());
      EXPECT_GE(a["critic_health"]["at_s"].get<double>(), 0.0);
    }
  }
  EXPECT_EQ(j["critics_healthy"].get<bool>(), healthy);
  EXPECT_EQ(j["deadline_met"].get<bool>(), !j["entry_time_s"].is_null() &&
                                               j["entry_time_s"].get<double>() <= s.deadline.t_p);
}

INSTANTIATE_TEST_SUITE_P(FiveScalings, PaperLiteral, ::testing::Values(0.5, 1.0, 1.5, 2.0, 2.5));

TEST(Simulation, IsDeterministic) {
  const Scenario s = load_scenario(kPaper, {parse_override("time.horizon=3")});
  const auto a = run(s, 1.0), b = run(s, 1.0);
  ASSERT_EQ(a.records.size(), b.records.size());
  for (std::size_t k = 0; k < a.records.size(); ++k)
    for (std::size_t i = 0; i < a.records[k].followers.size(); ++i) {
      ASSERT_EQ(a.records[k].followers[i].x, b.records[k].followers[i].x);
      ASSERT_EQ(a.records[k].followers[i].weights, b.records[k].followers[i].weights);
    }
}

TEST(Simulation, HealthMonitorCatchesAnExplodingEulerCritic) {
  // Literal explicit Euler at a large gain overflows; the monitor must stop it
  // before anything non-finite reaches the plant.
  const Scenario s = load_scenario(kPaper, {parse_override("learning.integrator.scheme=euler"),
                                            parse_override("learning.integrator.alpha=1e6"),
                                            parse_override("learning.integrator.alpha_cap=1e6"),
                                            parse_override("learning.health.fallback=initial"),
                                            parse_override("time.horizon=10")});
  const auto r = run(s, 1.0);
  EXPECT_EQ(r.summary["nonfinite_values"].get<long>(), 0);
  EXPECT_FALSE(r.summary["critics_healthy"].get<bool>());
  for (const auto& a : r.summary["agents"]) {
    if (a["critic_health"] == "healthy") continue;
    EXPECT_EQ(a["weights_final"], a["weights_initial"]);  // fell back to the initial critic
  }
}

TEST(Simulation, ReplayStackFillsOnSchedule) {
  // Samples every 0.05 s over [0.25, 8] s (the first full window ends at T_i): 156 offers, 80 kept.
  for (const char* selection : {"first", "fifo"}) {
    const Scenario s = load_scenario(kPaper, {parse_override("learning.enabled=false"), parse_override("time.horizon=10"),
                                              parse_override(std::string("learning.replay.selection=") + selection)});
    sim::Simulation sim(s, 1.0);
    sim.run([](const StepRecord&) {});
    // first (the paper's retained stack, paper.yaml's setting): the first 80; fifo: the last 80.
    const double oldest = std::string(selection) == "first" ? 0.25 : 8.0 - 79 * 0.05;
    for (const auto& a : sim.controllers()) {
      EXPECT_EQ(a.replay_stack().size(), 80) << selection;
      EXPECT_NEAR(a.replay_stack().samples().front().time, oldest, 1e-9) << selection;
      EXPECT_NEAR(a.replay_stack().samples().back().time, oldest + 79 * 0.05, 1e-9) << selection;
      EXPECT_GT(a.sigma_min(), 0.0);
      ASSERT_TRUE(a.informativity_time().has_value());
    }
  }
}

// With learning off there is no Bellman residual to report (the fixed critic
// is not fitted); with a fixed alpha_c the design's alpha_c is still computed
// and reported.
TEST(Simulation, LearningOffReportsNoResidualAndAFixedAlphaStillReportsTheDesignGain) {
  const auto base = load_scenario(kBaseline, {parse_override("time.horizon=2")});
  const auto off = run(base, 1.0);
  for (const auto& rec : off.records)
    for (const auto& f : rec.followers) ASSERT_TRUE(std::isnan(f.residual)) << "t = " << rec.t;
  const auto fixed = load_scenario(kPaper, {parse_override("time.horizon=2"), parse_override("learning.integrator.alpha=5")});
  const auto on = run(fixed, 1.0);
  for (const auto& a : on.summary["agents"]) {
    // null: the design asks for an infinite gain (an uninformative stack, as here); never the 0 of "not computed".
    const auto& req = a["alpha_c_required"];
    EXPECT_TRUE(req.is_null() || req.get<double>() > 0.0) << req;
    EXPECT_DOUBLE_EQ(a["alpha_c"].get<double>(), 5.0);
  }
}

// The paper retains the informative stack after T_E: a fifo stack that
// replaces what made it informative is reported, the retained one is not.
TEST(Informativity, AStackThatForgetsAfterTEIsReportedAndTheRetainedOneIsNot) {
  auto with = [](const std::string& selection) {
    return load_scenario(kBaseline, {parse_override("time.horizon=8.5"), parse_override("learning.replay.selection=" + selection),
                                     parse_override("learning.replay.informativity_threshold=1e-6")});
  };
  const auto fifo = run(with("fifo"), 0.5).summary;
  const auto first = run(with("first"), 0.5).summary;
  int lost = 0;
  for (std::size_t i = 0; i < 4; ++i) {
    const auto& f = fifo["agents"][i];
    const auto& r = first["agents"][i];
    ASSERT_TRUE(r["informativity_time_s"].is_number());
    // Retained: adding samples never lowers sigma_min, so the lowest since T_E is the value at T_E.
    EXPECT_TRUE(r["informativity_lost_at_s"].is_null()) << r;
    EXPECT_DOUBLE_EQ(r["sigma_min_lowest_after_informativity"].get<double>(), r["sigma_min_at_informativity"].get<double>());
    EXPECT_GE(r["sigma_min"].get<double>(), r["sigma_min_at_informativity"].get<double>());
    if (f["informativity_lost_at_s"].is_number()) {
      ++lost;
      EXPECT_GT(f["informativity_lost_at_s"].get<double>(), f["informativity_time_s"].get<double>());
      EXPECT_LE(f["sigma_min_lowest_after_informativity"].get<double>(), 1e-6);
    }
  }
  EXPECT_GT(lost, 0) << "fifo kept every stack informative: " << fifo["agents"];
  EXPECT_NE(fifo["verdict"].get<std::string>().find("the replay stack lost rank after T_E"), std::string::npos) << fifo["verdict"];
  EXPECT_EQ(first["verdict"].get<std::string>().find("lost rank"), std::string::npos) << first["verdict"];
}
