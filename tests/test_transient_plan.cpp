// The planned transient (agent/transient_plan.hpp): the closed-form sliding
// cost against quadrature, the planned slope against the analytic optimum of
// a pure power, the critic's greedy policy sliding on the planned line, the
// realised slope of an exact exponential, the critic.initial_from records,
// and what the plan does on the paper's scenario.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "kairos/agent/critic.hpp"
#include "kairos/agent/follower.hpp"
#include "kairos/agent/report.hpp"
#include "kairos/agent/transient_plan.hpp"
#include "kairos/sim/simulation.hpp"
#include "kairos/summary.hpp"

using namespace kairos;
using namespace kairos::agent;

namespace {
StatePenalty paper_like_penalty() {
  StatePenalty q;
  q.q = Vec{{1.0, 2.0, 0.5, 1.5}};  // anisotropic, so the position and velocity weights both count
  q.lambda_x = 19.15;
  q.kappa1 = 1.0, q.kappa2 = 0.7;
  q.gamma1 = 0.65, q.nu = 1.35;
  return q;
}
// Composite Simpson on Q along chi(t) = e^{-rt} (p0, -r p0), independent of the closed form.
double quadrature(const StatePenalty& q, const Vec& p0, double r, double H) {
  const int n = 200000;
  const double h = H / n;
  double s = 0.0;
  for (int k = 0; k <= n; ++k) {
    const double t = k * h;
    Vec chi(4);
    chi << p0 * std::exp(-r * t), -r * p0 * std::exp(-r * t);
    s += (k == 0 || k == n ? 1.0 : (k % 2 ? 4.0 : 2.0)) * q(chi);
  }
  return s * h / 3.0;
}
}  // namespace

TEST(TransientPlan, SlidingCostIsTheIntegralOfTheStatePenaltyAlongTheLine) {
  const StatePenalty q = paper_like_penalty();
  const Vec p0{{7.0, -4.0}};
  for (double r : {0.2, 0.78, 2.5})
    for (double H : {1.5, 60.0}) {
      const double closed = sliding_cost(q, p0, r, H), numeric = quadrature(q, p0, r, H);
      EXPECT_NEAR(closed / numeric, 1.0, 1e-6) << "r = " << r << ", H = " << H;
    }
  EXPECT_THROW(sliding_cost(q, p0, 0.0, 60.0), std::invalid_argument);
  EXPECT_THROW(sliding_cost(q, Vec{{1.0, 2.0, 3.0}}, 1.0, 60.0), std::invalid_argument);
}

// J(r) ~ (1 + r^2)^(k/2) / r for a pure power |chi|^k has its minimum at
// r = 1/sqrt(k - 1): k = 2 (a quadratic Q = I) gives 1, k = 2 nu = 2.7 gives 0.767.
TEST(TransientPlan, PlannedSlopeIsTheAnalyticOptimumOfAPurePower) {
  const Vec p0{{3.0, 4.0}};
  StatePenalty quadratic;
  quadratic.q = Vec::Ones(4);
  EXPECT_NEAR(planned_slope(quadratic, p0, 1e4), 1.0, 1e-5);
  StatePenalty power;
  power.q = Vec::Zero(4);
  power.lambda_x = 3.0, power.kappa1 = 0.0, power.kappa2 = 1.0, power.nu = 1.35;
  EXPECT_NEAR(planned_slope(power, p0, 1e4), 1.0 / std::sqrt(2 * 1.35 - 1), 1e-5);
  // The paper-like mix: a minimum, on either side the cost is higher.
  const StatePenalty q = paper_like_penalty();
  const double r = planned_slope(q, p0, 60.0);
  EXPECT_LT(sliding_cost(q, p0, r, 60.0), sliding_cost(q, p0, 1.02 * r, 60.0));
  EXPECT_LT(sliding_cost(q, p0, r, 60.0), sliding_cost(q, p0, r / 1.02, 60.0));
}

// The critic's greedy policy -U tanh(k G dV/dchi_v) has dV/dchi_v = 0 exactly
// on chi_v = -r chi_p: that is the line it slides on.
TEST(TransientPlan, TheCriticsPolicySlidesOnThePlannedLine) {
  CriticSpec spec;
  spec.basis = CriticSpec::Basis::QuadraticBowl;
  spec.normalisation = Vec{{5.0, 5.0, 3.0, 3.0}};
  spec.initial_weights = Vec::Ones(3);
  const CriticBasis basis(spec);
  const double r = 0.78, c_max = 5.1;
  const Vec w = transient_critic(r, c_max, 5.0, 3.0);
  EXPECT_DOUBLE_EQ(w(2), 0.5 * c_max);
  EXPECT_NEAR(std::abs(w(1)), 0.9 * 2 * std::sqrt(w(0) * w(2)), 1e-9) << "the bowl margin";
  for (const Vec& p : {Vec{{6.0, -2.0}}, Vec{{-0.3, 0.1}}}) {
    Vec chi(4);
    chi << p, -r * p;
    const Vec grad = basis.jacobian(chi).transpose() * w;
    EXPECT_LT(grad.tail(2).norm(), 1e-9 * (1 + grad.head(2).norm())) << "off the line";
    chi.tail(2) *= 1.1;  // faster than the line: the policy brakes (dV/dchi_v along chi_v)
    EXPECT_GT((basis.jacobian(chi).transpose() * w).tail(2).dot(chi.tail(2)), 0.0);
  }
  EXPECT_THROW(transient_critic(-1.0, c_max, 5.0, 3.0), std::invalid_argument);
}

TEST(TransientPlan, TheObserverRecoversTheSlopeOfAnExactExponential) {
  TransientObserver obs(1.0);
  const Vec p0{{8.0, 6.0}};
  const double r = 0.6;
  for (int k = 0; k < 400; ++k) {
    if (k == 10) {
      EXPECT_FALSE(obs.slope()) << "the first 20 % of the way is left out";
    }
    const double e = std::exp(-r * 0.01 * k);
    Vec chi(4);
    chi << p0 * e, -r * p0 * e;
    obs.add(chi);
  }
  ASSERT_TRUE(obs.slope());
  EXPECT_NEAR(*obs.slope(), r, 1e-12);
  EXPECT_EQ(obs.initial_position_error(), p0);
  // After |chi| entered the radius nothing more counts.
  Vec inside(4), outside(4);
  inside << 0.1, 0.1, 0.0, 0.0;
  outside << 5.0, 0.0, 5.0, 0.0;
  TransientObserver again(1.0);
  again.restore(obs.state());
  again.add(inside);
  again.add(outside);
  EXPECT_NEAR(*again.slope(), r, 1e-12);
}

// critic.initial_from records with "transient_plan": the agent plans at its
// first step; refused where the scenario has no quadratic_bowl learner.
TEST(TransientPlan, InitialFromRecordsAndTheirRefusals) {
  const std::string dir = ::testing::TempDir() + "/kairos-transient-plan-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  nlohmann::json plan;
  plan["agents"] = nlohmann::json::array();
  for (int id = 1; id <= 4; ++id) plan["agents"].push_back({{"id", id}, {"transient_plan", id != 3}});
  plan["agents"][2] = {{"id", 3}, {"learned_in_charge", false}, {"weights_final", std::vector<double>(6, 300.0)}};
  std::ofstream(dir + "/summary.json") << plan.dump();
  const std::string learned = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml";
  const Scenario s = load_scenario(learned, {parse_override("critic.initial_from=" + dir)});
  EXPECT_TRUE(s.critic.initial_critics[0].planned_transient);
  EXPECT_FALSE(s.critic.initial_critics[2].planned_transient);
  const auto refused = [&](const std::string& file, const std::string& text) {
    try {
      load_scenario(file, {parse_override("critic.initial_from=" + dir)});
      ADD_FAILURE() << "accepted; expected: " << text;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(text), std::string::npos) << e.what();
    }
  };
  refused(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml", "a planned transient needs learning.learner.basis");
  plan["agents"][0]["transient_plan"] = "yes";
  std::ofstream(dir + "/summary.json") << plan.dump();
  refused(learned, "transient_plan must be true or false");
  plan["agents"][0] = {{"id", 2}, {"transient_plan", true}};
  std::ofstream(dir + "/summary.json") << plan.dump();
  refused(learned, "agent 2 appears twice");
  std::filesystem::remove_all(dir);
}

// On paper-learned (C4) with every agent planned: each agent slides on its
// planned line, the closed form predicts its measured J_i within 25 %, the
// run costs less than 0.9 of the fixed-critic baseline's and enters earlier.
TEST(TransientPlan, OnThePaperScenarioThePlanComesTrueAndCostsLess) {
  const std::string dir = ::testing::TempDir() + "/kairos-transient-plan-run-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  nlohmann::json plan;
  for (int id = 1; id <= 4; ++id) plan["agents"].push_back({{"id", id}, {"transient_plan", true}});
  std::ofstream(dir + "/plan.json") << plan.dump();
  const auto summary_of = [](const Scenario& s) {
    sim::Simulation sim(s, 1.0);
    RunStatistics st(s, sim.design().lambda_x);
    sim.run([&](StepRecord& r) { st.add(r); });
    std::vector<nlohmann::json> reports;
    for (const auto& a : sim.controllers()) reports.push_back(agent_report(s, a));
    return build_summary(s, 1.0, sim.design(), st, reports, 0.0);
  };
  const auto planned = summary_of(load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml",
                                                {parse_override("critic.initial_from=" + dir + "/plan.json"),
                                                 parse_override("learning.excitation={kind: none}")}));
  const auto fixed = summary_of(load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml", {}));
  for (const auto& a : planned["agents"]) {
    const auto& t = a["transient"];
    ASSERT_TRUE(t["planned_slope"].is_number() && t["realized_slope"].is_number()) << a.dump();
    const double planned_slope = t["planned_slope"].get<double>(), realized = t["realized_slope"].get<double>();
    EXPECT_NEAR(realized / planned_slope, 1.0, 0.1) << "agent " << a["id"];
    const double j = planned["cost"]["per_agent"][a["id"].get<int>() - 1].get<double>();
    EXPECT_NEAR(j / t["predicted_cost_planned"].get<double>(), 1.0, 0.25) << "agent " << a["id"];
    EXPECT_GE(a["updates_accepted"].get<int>(), 1) << "agent " << a["id"] << " never handed over after the plan";
  }
  EXPECT_TRUE(planned["deadline_met"].get<bool>());
  EXPECT_LT(planned["cost"]["total"].get<double>(), 0.9 * fixed["cost"]["total"].get<double>());
  EXPECT_LT(planned["entry_time_s"].get<double>(), fixed["entry_time_s"].get<double>());
  EXPECT_LE(planned["formation_error_final"].get<double>(), fixed["formation_error_final"].get<double>());
  std::filesystem::remove_all(dir);
}
