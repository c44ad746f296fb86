// Certified off-policy learning: the exploration-compensated residual is
// exact on a linear-quadratic problem, certification rejects what it must,
// and with certification on learning never ends worse than the policy it
// started from.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include "kairos/agent/certification.hpp"
#include "kairos/agent/off_policy.hpp"
#include "kairos/agent/bellman.hpp"
#include "kairos/rk4.hpp"
#include "kairos/sim/simulation.hpp"
#include "kairos/summary.hpp"
#include "kairos/agent/report.hpp"

using namespace kairos;
using namespace kairos::agent;

namespace {

// A double integrator p' = v, v' = g u + n(t) under the target policy
// pi = -kp p - kv v, cost p^2 + v^2 + U(pi) with u_bar = 1e4 (so U(pi) = r pi^2
// to ~1e-9). Its value is x^T P x with P from the Lyapunov equation.
struct Lq {
  double g = 2.0, kp = 1.0, kv = 1.5, r = 1.0, ubar = 1e4, dt = 1e-3;
  CriticBasis basis = make_basis();
  static CriticBasis make_basis() {
    CriticSpec s;
    s.basis = CriticSpec::Basis::Quadratic;
    s.normalisation = Vec::Ones(2);
    s.initial_weights = Vec::Zero(3);
    return CriticBasis(s);
  }
  Mat value_matrix() const {
    const double a = g * kp, b = g * kv;
    const double q11 = 1 + r * kp * kp, q12 = r * kp * kv, q22 = 1 + r * kv * kv;
    const double p12 = q11 / (2 * a), p22 = (2 * p12 + q22) / (2 * b), p11 = a * p22 + b * p12 - q12;
    Mat p(2, 2);
    p << p11, p12, p12, p22;
    return p;
  }
  TargetPolicy target() const {
    return [this](const Vec& chi, const Vec&) { return Vec::Constant(1, -kp * chi(0) - kv * chi(1)); };
  }
  StatePenalty penalty() const { return {Vec::Ones(2), 0.0, 1, 1, 0.65, 1.35}; }
  // One window of 250 steps under the behaviour u = pi + excitation, with a neighbour drive n.
  std::vector<WindowPoint> window(Vec x, double t0, double excitation, double drive) const {
    std::vector<WindowPoint> pts;
    for (int k = 0; k <= 250; ++k) {
      const double t = t0 + k * dt;
      const double u = -kp * x(0) - kv * x(1) + excitation * (std::sin(3 * t) + 0.6 * std::cos(7 * t));
      const double n = drive * std::sin(2 * t);
      pts.push_back({x, Vec::Constant(1, u), Vec::Constant(1, g), Vec{{0.0, n}}});
      x = rk4_step([&](double, const Vec& s) { return Vec{{s(1), g * u + n}}; }, t, x, dt);
    }
    return pts;
  }
};

}  // namespace

TEST(OffPolicyResidual, IsExactOnALinearQuadraticProblemWithKnownExcitation) {
  Lq lq;
  const Vec w_star = lq.basis.weights_of_quadratic_form(lq.value_matrix());
  for (int trial = 0; trial < 10; ++trial) {
    const Vec x0{{std::cos(trial) * 2.0, std::sin(1.7 * trial) * 1.5}};
    const auto pts = lq.window(x0, 0.3 * trial, 0.8, 0.5);
    const auto s = off_policy_sample(lq.basis, pts, lq.dt, lq.target(), lq.penalty(), Vec::Constant(1, lq.ubar),
                                     Vec::Constant(1, lq.r));
    const double delta = bellman_residual(w_star, s.delta_psi, s.rho);
    EXPECT_LT(std::abs(delta), 2e-3 * std::abs(s.rho)) << "trial " << trial << ": delta " << delta << ", rho " << s.rho;
    // The same data with the excitation and the neighbour drive ignored (the
    // on-policy residual) is far from zero: the compensation is what makes it exact.
    std::vector<WindowPoint> naive = pts;
    for (auto& p : naive) {
      p.command = lq.target()(p.chi, p.input_gain);
      p.neighbour_drive.setZero();
    }
    const auto n = off_policy_sample(lq.basis, naive, lq.dt, lq.target(), lq.penalty(), Vec::Constant(1, lq.ubar),
                                     Vec::Constant(1, lq.r));
    EXPECT_GT(std::abs(bellman_residual(w_star, n.delta_psi, n.rho)), 20 * std::abs(delta) + 1e-3);
  }
}

TEST(Certification, AcceptsTheTrueValueAndRejectsWhatIsNotABowlOrDoesNotFit) {
  Lq lq;
  const Mat p = lq.value_matrix();
  const Vec w_star = lq.basis.weights_of_quadratic_form(p);
  std::vector<OffPolicySample> stack;
  std::vector<Vec> probes;
  for (int k = 0; k < 12; ++k) {
    const auto pts = lq.window(Vec{{2.0 * std::cos(k), 1.5 * std::sin(2.0 * k)}}, 0.1 * k, 0.8, 0.3);
    stack.push_back(off_policy_sample(lq.basis, pts, lq.dt, lq.target(), lq.penalty(), Vec::Constant(1, lq.ubar),
                                      Vec::Constant(1, lq.r)));
    probes.push_back(pts.front().chi);
  }
  // The recent closed loop under pi from (3, -1).
  std::vector<Vec> recent;
  Vec x{{3.0, -1.0}};
  for (int k = 0; k < 2000; ++k) {
    recent.push_back(x);
    x = rk4_step([&](double, const Vec& s) { return Vec{{s(1), lq.g * (-lq.kp * s(0) - lq.kv * s(1))}}; }, 0, x, lq.dt);
  }
  const CertificationLimits lim{0.1, 0.05, 0.9, 0.25};
  const auto ok = certify(lq.basis, w_star, stack, probes, recent, 250, lim);
  EXPECT_TRUE(ok.accepted) << ok.reason;
  EXPECT_LT(ok.residual_ratio, 0.01);

  // An indefinite quadratic (a saddle) is not a bowl.
  Mat saddle = p;
  saddle(1, 1) = -p(1, 1);
  const auto no_bowl = certify(lq.basis, lq.basis.weights_of_quadratic_form(saddle), stack, probes, recent, 250, lim);
  EXPECT_FALSE(no_bowl.accepted);
  EXPECT_NE(no_bowl.reason.find("not a bowl"), std::string::npos) << no_bowl.reason;

  // A bowl of the wrong size fits the Bellman data badly.
  const auto misfit = certify(lq.basis, 3.0 * w_star, stack, probes, recent, 250, lim);
  EXPECT_FALSE(misfit.accepted);
  EXPECT_NE(misfit.reason.find("Bellman residual too large"), std::string::npos) << misfit.reason;

  // The trust region: a candidate whose policy would move the commands too far.
  const auto far = certify(lq.basis, w_star, stack, probes, recent, 250, lim, [](const Vec&) { return 0.9; });
  EXPECT_FALSE(far.accepted);
  EXPECT_NE(far.reason.find("trust region"), std::string::npos);
}

namespace {
struct LearnedRun {
  nlohmann::json summary;
  std::vector<double> t, cost;  ///< sum_i J_i(t_k) per step
  std::vector<Vec> commands;    ///< every agent's u_c(k), stacked
};
LearnedRun run(const std::vector<Override>& ov, double scale) {
  const Scenario s = load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml", ov);
  sim::Simulation sim(s, scale);
  RunStatistics st(s, sim.design().lambda_x);
  LearnedRun out;
  sim.run([&](StepRecord& r) {
    st.add(r);
    double total = 0.0;
    Vec u(s.m * s.followers_count());
    for (std::size_t i = 0; i < r.followers.size(); ++i) {
      total += r.followers[i].cost;
      u.segment(static_cast<Eigen::Index>(i) * s.m, s.m) = r.followers[i].command;
    }
    out.t.push_back(r.t);
    out.cost.push_back(total);
    out.commands.push_back(u);
  });
  std::vector<nlohmann::json> reports;
  for (const auto& a : sim.controllers()) reports.push_back(agent::agent_report(s, a));
  out.summary = build_summary(s, scale, sim.design(), st, reports, 0.0);
  return out;
}
/// A critic.initial_from file that has every agent of paper-learned plan its
/// transient; removed when the test ends.
class PlanForEveryAgent {
 public:
  PlanForEveryAgent() : path_(::testing::TempDir() + "/kairos-plan-" + std::to_string(::getpid()) + ".json") {
    nlohmann::json plan;
    for (int id = 1; id <= 4; ++id) plan["agents"].push_back({{"id", id}, {"transient_plan", true}});
    std::ofstream(path_) << plan.dump();
  }
  ~PlanForEveryAgent() { std::filesystem::remove(path_); }
  PlanForEveryAgent(const PlanForEveryAgent&) = delete;
  PlanForEveryAgent& operator=(const PlanForEveryAgent&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};
/// J over [from, T] of a run, from its cumulative cost.
double cost_from(const LearnedRun& r, double from) {
  for (std::size_t k = 0; k < r.t.size(); ++k)
    if (r.t[k] >= from - 1e-9) return r.cost.back() - r.cost[k];
  return 0.0;
}
}  // namespace

// With certification on, no configuration of the ablation ends worse than the
// same configuration with learning off (the admissible policy it started from,
// with the same exploration): entry time, final formation error, and the cost
// J from the latest first hand-over to the end.
class CertifiedNeverWorse : public ::testing::TestWithParam<std::tuple<int, double>> {};

TEST_P(CertifiedNeverWorse, ThanThePolicyItStartedFrom) {
  const PlanForEveryAgent plan;
  const std::vector<std::vector<std::string>> configs = {
      {},  // paper-learned.yaml: structured quadratic learner, least squares and the greedy step
      {"learning.compensate_neighbours=false"},
      // the paper's two-power gradient flow on the same off-policy residual, in the critic's own basis
      {"learning.learner.basis=same", "learning.learner.evaluation=gradient_flow", "learning.replay.period=0.05",
       "learning.replay.stop=8", "learning.certification.start=0", "learning.certification.stop=60",
       "learning.certification.ready_saturation=1", "learning.certification.policy_trust=0.1",
       "learning.certification.residual_tolerance=0.2", "learning.integrator.newton_iterations=3"},
      // the gradient flow with the structured learner: the same projection and closed-loop checks
      {"learning.learner.evaluation=gradient_flow"},
      // the planned transient of deploy/episodes.py's planned episodes: learning on top of the plan
      {"critic.initial_from=" + plan.path(), "learning.excitation={kind: none}"}};
  const auto [c, scale] = GetParam();
  std::vector<Override> ov;
  for (const auto& x : configs[static_cast<std::size_t>(c)]) ov.push_back(parse_override(x));
  const auto learned = run(ov, scale);
  ov.push_back(parse_override("learning.enabled=false"));
  const auto fixed = run(ov, scale);
  const auto& l = learned.summary;
  const auto& f = fixed.summary;
  ASSERT_TRUE(f["deadline_met"].get<bool>());
  EXPECT_TRUE(l["deadline_met"].get<bool>()) << l["verdict"];
  EXPECT_LE(l["entry_time_s"].get<double>(), f["entry_time_s"].get<double>() + 0.011);
  EXPECT_LE(l["formation_error_final"].get<double>(), 1.01 * f["formation_error_final"].get<double>() + 1e-9);
  EXPECT_TRUE(l["critics_healthy"].get<bool>());
  EXPECT_EQ(l["nonfinite_values"].get<long>(), 0);
  const auto& after = l["cost"]["after_handover"];
  if (!after.is_null()) {
    const double t_l = after["from_s"].get<double>();
    EXPECT_NEAR(after["total"].get<double>(), cost_from(learned, t_l), 1e-6 * cost_from(learned, t_l));
    EXPECT_LE(after["total"].get<double>(), 1.02 * cost_from(fixed, t_l)) << "from t_L = " << t_l;
  }
  if (c == 0 || c == 4) {  // the structured learner takes charge on every agent
    for (const auto& a : l["agents"]) EXPECT_GE(a["updates_accepted"].get<long>(), 1) << "agent " << a["id"];
    ASSERT_FALSE(after.is_null());
    EXPECT_LE(after["total"].get<double>(), 0.7 * cost_from(fixed, after["from_s"].get<double>()));
  }
}

INSTANTIATE_TEST_SUITE_P(Ablation, CertifiedNeverWorse,
                         ::testing::Combine(::testing::Values(0, 1, 2, 3, 4), ::testing::Values(0.5, 1.0, 1.5, 2.0, 2.5)));

// The control switch: learning.hand_over=false learns and certifies as with
// hand-overs but never hands over, so its closed loop is the fixed critic's
// with the same exploration, value for value; a hand-over changes the
// commands that follow it, and none before it.
TEST(HandOver, TheControlNeverHandsOverAndAHandOverChangesWhatFollows) {
  const auto learned = run({}, 1.0);
  const auto control = run({parse_override("learning.hand_over=false")}, 1.0);
  const auto off = run({parse_override("learning.enabled=false")}, 1.0);
  ASSERT_EQ(control.commands.size(), off.commands.size());
  for (std::size_t k = 0; k < off.commands.size(); ++k)
    ASSERT_EQ(control.commands[k], off.commands[k]) << "step " << k;
  long certified = 0;
  for (const auto& a : control.summary["agents"]) {
    EXPECT_EQ(a["updates_accepted"].get<long>(), 0);
    certified += a["certified_not_handed_over"].get<long>();
    for (const auto& cand : a["candidates"]) EXPECT_FALSE(cand["installed"].get<bool>());
  }
  EXPECT_GT(certified, 0) << "the control certified no candidate: it is no control for learning";
  EXPECT_TRUE(control.summary["cost"]["after_handover"].is_null());
  // The learned run: identical up to the first hand-over's step, different after.
  const double first = learned.summary["cost"]["after_handover"]["earliest_first_handover_s"].get<double>();
  std::size_t k = 0;
  for (; k < learned.t.size() && learned.t[k] <= first + 1e-9; ++k)
    ASSERT_EQ(learned.commands[k], control.commands[k]) << "t = " << learned.t[k];
  bool differs = false;
  for (; k < learned.t.size() && learned.t[k] <= first + 0.05; ++k) differs = differs || learned.commands[k] != control.commands[k];
  EXPECT_TRUE(differs) << "the hand-over at " << first << " s changed no command in the next 50 ms";
}

// critic.initial_from: each agent starts from the critic in charge at the end
// of an earlier run (a learned quadratic_bowl one, or the critic's own), and
// a file that does not fit the scenario is refused with what was wrong.
TEST(InitialFrom, AgentsStartFromTheCriticsAnEarlierRunEndedWith) {
  // A directory of this process's own: two test runs at once must not share it.
  const std::string dir = ::testing::TempDir() + "/kairos-initial-from-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  nlohmann::json summary;
  summary["agents"] = nlohmann::json::array();
  for (int id = 1; id <= 4; ++id) {
    if (id == 3)
      summary["agents"].push_back({{"id", id}, {"learned_in_charge", false}, {"weights_final", std::vector<double>(6, 250.0)}});
    else
      summary["agents"].push_back({{"id", id}, {"learned_in_charge", true}, {"weights_in_charge", {1000.0 * id, 40.0, 5.0}}});
  }
  std::ofstream(dir + "/summary.json") << summary.dump();
  const Scenario s = load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml",
                                   {parse_override("critic.initial_from=" + dir)});
  const auto design = design_deadline(s);
  for (int i = 0; i < 4; ++i) {
    FollowerController a(s, i, design);
    if (i == 2) {
      EXPECT_FALSE(a.learned_in_charge());
      EXPECT_EQ(a.weights_in_charge(), Vec::Constant(6, 250.0));
    } else {
      EXPECT_TRUE(a.learned_in_charge());
      EXPECT_EQ(a.weights_in_charge(), (Vec{{1000.0 * (i + 1), 40.0, 5.0}}));
    }
  }
  summary["agents"][0]["weights_in_charge"] = {1.0, 5.0, 1.0};  // a saddle
  std::ofstream(dir + "/summary.json") << summary.dump();
  try {
    load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml", {parse_override("critic.initial_from=" + dir)});
    ADD_FAILURE() << "a saddle was accepted as a starting critic";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("agent 1's learned critic is not a bowl"), std::string::npos) << e.what();
  }
  summary["agents"].erase(3);
  summary["agents"][0]["weights_in_charge"] = {1.0, 0.5, 1.0};
  std::ofstream(dir + "/summary.json") << summary.dump();
  try {
    load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml", {parse_override("critic.initial_from=" + dir)});
    ADD_FAILURE() << "a file without agent 4 was accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("no critic for agent 4"), std::string::npos) << e.what();
  }
  try {
    load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml", {parse_override("critic.initial_from=" + dir)});
    ADD_FAILURE() << "a learned critic was accepted by a scenario without a learner basis";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("no learning.learner.basis"), std::string::npos) << e.what();
  }
  std::filesystem::remove_all(dir);
}

// On another graph (a random seven-follower one, tests/scenarios/random7.yaml,
// with paper-learned.yaml's learning section and deadline.informativity_bound,
// as learning-table.py --learning-from builds it) at s = 2.5: every agent
// hands over, and no agent's J over [t_L, T] is above 1.02 of its own in the
// control that never hands over. Without the step back (certification.step_back)
// agent 1 ended 1.20x its control here.
TEST(OtherGraphs, OnARandomSevenFollowerGraphNoAgentEndsWorseThanItsControl) {
  YAML::Node graph = YAML::LoadFile(KAIROS_SOURCE_DIR "/tests/scenarios/random7.yaml");
  const YAML::Node learned = YAML::LoadFile(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml");
  graph["learning"] = learned["learning"];
  graph["deadline"]["informativity_bound"] = learned["deadline"]["informativity_bound"];
  YAML::Emitter out;
  out << graph;
  const auto per_agent = [&](const std::vector<Override>& ov) {
    const Scenario s = load_scenario_text(out.c_str(), "random7-learned.yaml", ov);
    sim::Simulation sim(s, 2.5);
    RunStatistics st(s, sim.design().lambda_x);
    std::vector<std::vector<double>> cost(static_cast<std::size_t>(s.followers_count()));
    sim.run([&](StepRecord& r) {
      st.add(r);
      for (std::size_t i = 0; i < r.followers.size(); ++i) cost[i].push_back(r.followers[i].cost);
    });
    std::vector<nlohmann::json> reports;
    for (const auto& a : sim.controllers()) reports.push_back(agent::agent_report(s, a));
    return std::make_pair(build_summary(s, 2.5, sim.design(), st, reports, 0.0), cost);
  };
  const auto [learned_summary, learned_cost] = per_agent({});
  const auto [control_summary, control_cost] = per_agent({parse_override("learning.hand_over=false")});
  const auto& after = learned_summary["cost"]["after_handover"];
  ASSERT_FALSE(after.is_null());
  const auto k = static_cast<std::size_t>(std::llround(after["from_s"].get<double>() / 0.01));
  for (std::size_t i = 0; i < learned_cost.size(); ++i) {
    EXPECT_GE(learned_summary["agents"][i]["updates_accepted"].get<long>(), 1) << "agent " << i + 1;
    const double mine = learned_cost[i].back() - learned_cost[i][k], control = control_cost[i].back() - control_cost[i][k];
    EXPECT_LE(mine, 1.02 * control) << "agent " << i + 1 << " from t_L = " << after["from_s"];
  }
  EXPECT_TRUE(learned_summary["deadline_met"].get<bool>());
  EXPECT_LE(learned_summary["formation_error_final"].get<double>(), control_summary["formation_error_final"].get<double>());
}
