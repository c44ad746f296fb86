// Scenario loading: the paper's values, overrides, and one clear error per
// kind of malformed input.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cctype>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <set>
#include <sstream>
#include <thread>

#include "kairos/attacker/attacker.hpp"
#include "kairos/files.hpp"
#include "kairos/input_model.hpp"
#include "kairos/plant/plant.hpp"
#include "kairos/rk4.hpp"
#include "kairos/scenario.hpp"
#include "kairos/signals.hpp"

using namespace kairos;

namespace {
const std::string kPaper = KAIROS_SOURCE_DIR "/deploy/scenarios/paper.yaml";
const std::string kBaseline = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml";

std::string read(const std::string& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}
}  // namespace

TEST(Scenario, PaperHoldsSectionSix) {
  const Scenario s = load_scenario(kPaper);
  EXPECT_EQ(s.n, 4);
  EXPECT_EQ(s.m, 2);
  EXPECT_EQ(s.followers_count(), 4);
  EXPECT_EQ(s.time.dt, 0.01);
  EXPECT_EQ(s.time.steps(), 6000);
  EXPECT_TRUE(s.graph.pinning().isApprox(Vec{{1.4, 0, 0, 1.2}}));
  EXPECT_EQ(s.graph.neighbours(0), (std::vector<int>{1, 3}));
  EXPECT_EQ(s.learning.window, 0.25);
  EXPECT_EQ(s.learning.replay.period, 0.05);
  EXPECT_EQ(s.learning.replay.stop, 8.0);
  EXPECT_EQ(s.learning.replay.capacity, 80);
  EXPECT_TRUE(s.critic.initial_weights.isApprox(Vec::Constant(6, 50.0)));
  EXPECT_EQ(s.critic.basis, CriticSpec::Basis::Gaussian);
  EXPECT_TRUE(s.critic.normalisation.isApprox(Vec{{5, 5, 3, 3}}));
  EXPECT_EQ(s.learning.gamma1, 0.65);
  EXPECT_EQ(s.learning.gamma2, 1.70);
  EXPECT_EQ(s.learning.k1, 1.20);
  EXPECT_EQ(s.learning.k2, 0.18);
  EXPECT_TRUE(s.control.r.isApprox(Vec{{0.08, 0.08}}));
  EXPECT_TRUE(s.control.u_bar.isApprox(Vec{{40, 40}}));
  EXPECT_TRUE(s.learning.enabled);
  EXPECT_TRUE(s.followers[2].x0.isApprox(Vec{{-4, 9, 2.0, 2.3}}));
  EXPECT_TRUE(s.followers[3].offset.isApprox(Vec{{10, 6, 0, 0}}));
  EXPECT_TRUE(s.leader.x0.isApprox(Vec{{0, 0, 1.2, 1.6}}));

  // The FDI signal of follower 2 against the paper's formula, off before 8 s.
  const attacker::Attacker atk(s);
  EXPECT_EQ(atk.injection(1, 7.99).norm(), 0.0);
  const double t = 9.3, ta = 8, th = 0.7, ph = 0.75, env = std::exp(-0.08 * (t - ta));
  EXPECT_NEAR(atk.injection(1, t)(0), env * (0.46 * std::sin(1.07 * t + th) + 0.11 * std::cos(1.41 * t + ph)), 1e-12);
  EXPECT_NEAR(atk.injection(1, t)(1), env * (0.34 * std::cos(1.18 * t + ph) + 0.19 * std::sin(1.55 * t + th)), 1e-12);
  // The disturbance of follower 3.
  const plant::Plant p(s, 1.0);
  const double e = std::exp(-0.06 * t);
  EXPECT_NEAR(p.disturbance(2, t)(0), e * (0.045 * std::sin(1.5 * t) + 0.018 * std::cos(2.34 * t + 0.6)), 1e-12);
  EXPECT_NEAR(p.disturbance(2, t)(1), e * (0.040 * std::cos(1.66 * t) + 0.020 * std::sin(2.63 * t + 0.4)), 1e-12);
  // The drift of follower 4 against Section VI's F_ix, F_iy.
  const Vec x{{1.5, -2.0, 0.7, -1.1}};
  const double vx = 0.7, vy = -1.1, px = 1.5, py = -2.0, ti = 2.1, thi = 0.7 * 3;
  const double c = 0.02 * vx * vy / (1 + 0.2 * (vx * vx + vy * vy));
  const Vec f = plant::drift(s.drift, 3, ti, x);
  EXPECT_NEAR(f(2), -0.30 * vx + 0.16 * std::sin(0.45 * px) + 0.05 * std::sin(py * vx / 8) + 0.035 * std::cos(0.8 * ti + thi) + c, 1e-14);
  EXPECT_NEAR(f(3), -0.28 * vy + 0.15 * std::sin(0.42 * py) + 0.05 * std::sin(px * vy / 8) + 0.035 * std::sin(0.7 * ti + thi) - c, 1e-14);
  const Vec g = input_diagonal(s.input_matrix, 3, x);
  EXPECT_NEAR(g(0), 1 + 0.08 * std::cos(0.30 * px + 0.20 * 3), 1e-14);
  EXPECT_NEAR(g(1), 0.95 + 0.08 * std::sin(0.25 * py - 0.20 * 3), 1e-14);
}

TEST(Signals, OverAStepTheyEqualTheSignalAtRk4sThreeTimes) {
  // SinusoidsOverStep against value() at t, t + h/2 and t + h: the value at
  // t is computed the same way (bitwise equal), the two rotated ones agree
  // to the rounding of value()'s own argument (omega t grows with t). Steps
  // before, across and after the window's start and stop, and a step across
  // a start where exp(-decay (t - start)) before it would overflow.
  DecayingSinusoids sig;
  sig.start = 2.0, sig.stop = 7.0, sig.decay = 0.06;
  sig.channels = {{{SinusoidTerm::Kind::Sin, 0.045, 1.3, 0.2}, {SinusoidTerm::Kind::Cos, 0.018, 2.2, -0.4}},
                  {{SinusoidTerm::Kind::Cos, 0.04, 1.5, 0.0}, {SinusoidTerm::Kind::Sin, 0.02, 2.45, 0.7}}};
  const double h = 0.01;
  const SinusoidsOverStep over(sig, h);
  for (const double t : {0.5, 1.995, 1.99, 3.3, 6.99, 6.995, 7.5}) {
    SmallVec a, b, c;
    over.evaluate(t, a, b, c);
    EXPECT_EQ(a, sig.value(t)) << "t = " << t;
    EXPECT_LT((b - sig.value(t + 0.5 * h)).cwiseAbs().maxCoeff(), 1e-16) << "t = " << t;
    EXPECT_LT((c - sig.value(t + h)).cwiseAbs().maxCoeff(), 1e-16) << "t = " << t;
  }
  sig.start = 0.0, sig.stop = std::numeric_limits<double>::infinity();
  const SinusoidsOverStep always(sig, h);
  for (const double t : {59.99, 1000.123}) {
    SmallVec a, b, c;
    always.evaluate(t, a, b, c);
    EXPECT_EQ(a, sig.value(t));
    const double tolerance = 4e-16 * 2.45 * t * 0.065;  // ulp(omega t) times the amplitudes
    EXPECT_LT((b - sig.value(t + 0.5 * h)).cwiseAbs().maxCoeff(), tolerance) << "t = " << t;
    EXPECT_LT((c - sig.value(t + h)).cwiseAbs().maxCoeff(), tolerance) << "t = " << t;
  }
  sig.start = 100.0, sig.decay = 10.0;
  const SinusoidsOverStep late(sig, h);
  SmallVec a, b, c;
  const double t = 99.995;
  late.evaluate(t, a, b, c);
  EXPECT_EQ(a.norm(), 0.0);
  EXPECT_TRUE(b.allFinite() && c.allFinite());  // the envelope directly, not exp(-decay (t - start)) * ...
  const double tolerance = 4e-16 * 2.45 * t * 0.065;
  EXPECT_LT((b - sig.value(t + 0.5 * h)).cwiseAbs().maxCoeff(), tolerance);
  EXPECT_LT((c - sig.value(t + h)).cwiseAbs().maxCoeff(), tolerance);
}

TEST(Plant, AStepIsRk4OfTheDriftInputAndDisturbanceEvaluatedDirectly) {
  // The plant takes the time-only terms over a step from SinusoidsOverStep;
  // here RK4 with drift(spec, i, t, x), input_diagonal and disturbance(i, t)
  // evaluated at each stage's own time, 200 steps from the paper's start.
  const Scenario s = load_scenario(kPaper);
  plant::Plant p(s, 1.0);
  std::vector<Vec> applied(static_cast<std::size_t>(p.followers()), Vec{{3.0, -2.0}});
  std::vector<Vec> x;
  for (int i = 0; i < p.followers(); ++i) x.push_back(p.state(i));
  for (int k = 0; k < 200; ++k) {
    for (int i = 0; i < p.followers(); ++i) {
      auto f = [&](double t, const Vec& xi) {
        Vec dx = plant::drift(s.drift, i, t, SmallVec(xi));
        dx.tail(2) += input_diagonal(s.input_matrix, i, SmallVec(xi)).cwiseProduct(applied[0]) +
                      input_diagonal(s.disturbance_matrix, i, SmallVec(xi)).cwiseProduct(p.disturbance(i, t));
        return dx;
      };
      x[static_cast<std::size_t>(i)] = rk4_step(f, p.time(), x[static_cast<std::size_t>(i)], s.time.dt);
    }
    p.step(applied);
  }
  for (int i = 0; i < p.followers(); ++i)
    EXPECT_LT((p.state(i) - x[static_cast<std::size_t>(i)]).norm(), 1e-12 * (1 + x[static_cast<std::size_t>(i)].norm())) << "follower " << i + 1;
}

TEST(Scenario, BaselineDiffersOnlyInTheCritic) {
  const Scenario a = load_scenario(kPaper), b = load_scenario(kBaseline);
  EXPECT_FALSE(b.learning.enabled);
  EXPECT_EQ(b.critic.basis, CriticSpec::Basis::GaussianBowl);
  EXPECT_TRUE(a.critic.centres.isApprox(b.critic.centres));
  EXPECT_LE(b.deadline.t_p, 25.0);
  EXPECT_LE(b.deadline.residual_radius, 1.0);
  EXPECT_TRUE(a.graph.h_matrix().isApprox(b.graph.h_matrix()));
}

TEST(Scenario, OverridesApplyAndScaleInitialErrors) {
  const Scenario s = load_scenario(kPaper, {parse_override("learning.enabled=false"), parse_override("time.horizon=2"),
                                            parse_override("followers.0.x0=[1, 2, 3, 4]")});
  EXPECT_FALSE(s.learning.enabled);
  EXPECT_EQ(s.time.steps(), 200);
  EXPECT_TRUE(s.followers[0].x0.isApprox(Vec{{1, 2, 3, 4}}));
  // x_i(0) = x0(0) + h_i + S (x_i(0) - x0(0) - h_i)
  const Vec base = s.leader.x0 + s.followers[1].offset;
  EXPECT_TRUE(s.scaled_initial_state(1, 2.5).isApprox(base + 2.5 * (s.followers[1].x0 - base)));
  EXPECT_THROW(parse_override("no-equals-sign"), UsageError);
}

// Without overrides the resolved text is the file's own, comments and all;
// an override, or a recorded attack named relative to the file, emits the
// tree again (the recording's name made absolute, so the run directory finds it).
TEST(Scenario, TheResolvedTextIsTheFileUnlessSomethingChangedIt) {
  std::ifstream in(kBaseline);
  std::stringstream file;
  file << in.rdbuf();
  const std::string r = resolved_scenario_yaml(kBaseline, {});
  ASSERT_EQ(r.substr(0, r.find('\n') + 1), "# Resolved from " + kBaseline + " with 0 override(s); fields not written take their documented defaults.\n");
  EXPECT_EQ(r.substr(r.find('\n') + 1), file.str());
  EXPECT_EQ(load_resolved_scenario(kBaseline, {}).yaml, r);
  const std::string changed = resolved_scenario_yaml(kBaseline, {parse_override("time.horizon=3")});
  EXPECT_EQ(changed.find("# Kairos scenario"), std::string::npos);  // emitted: no comments
  EXPECT_NE(changed.find("horizon: 3"), std::string::npos);

  const auto dir = std::filesystem::path(::testing::TempDir()) / ("kairos-resolved-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto path = (dir / "s.yaml").string();
  std::ofstream(path) << "# a comment\nattacks:\n  - {file: rec/a.jsonl}\n  - {file: /abs/b.jsonl}\n";
  const std::string rel = resolved_scenario_yaml(path, {});
  EXPECT_EQ(rel.find("# a comment"), std::string::npos);
  EXPECT_NE(rel.find((dir / "rec/a.jsonl").lexically_normal().string()), std::string::npos) << rel;
  EXPECT_NE(rel.find("/abs/b.jsonl"), std::string::npos) << rel;
  std::ofstream(path) << "# a comment\nattacks:\n  - {file: /abs/b.jsonl}\n  - {kind: x}\n";
  EXPECT_NE(resolved_scenario_yaml(path, {}).find("# a comment"), std::string::npos);  // nothing relative: verbatim
  std::filesystem::remove_all(dir);
}

// kairos-sim loads its scenario and the resolved text it writes from one
// parse; each must equal what the two separate loaders give.
TEST(Scenario, TheOneParseLoaderEqualsTheTwoLoaders) {
  const std::vector<Override> sets = {parse_override("time.horizon=3"), parse_override("followers.1.x0=[0.5, 1, 0, 0]"),
                                      parse_override("faults.seed=17")};
  for (const auto& path : {kPaper, kBaseline}) {
    const ResolvedScenario r = load_resolved_scenario(path, sets);
    EXPECT_EQ(r.yaml, resolved_scenario_yaml(path, sets)) << path;
    const Scenario s = load_scenario(path, sets);
    EXPECT_EQ(r.scenario.time.steps(), s.time.steps());
    EXPECT_EQ(r.scenario.followers[1].x0, s.followers[1].x0);
    EXPECT_EQ(r.scenario.faults.seed, s.faults.seed);
    EXPECT_EQ(r.scenario.critic.initial_weights, s.critic.initial_weights);
    // The resolved text loads back into the same scenario.
    const Scenario again = load_scenario_text(r.yaml, path);
    EXPECT_EQ(again.time.steps(), 300);
    EXPECT_EQ(again.followers[1].x0, r.scenario.followers[1].x0);
  }
  try {
    load_resolved_scenario(kBaseline, {parse_override("time.dt=-1")});
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("(from --set time.dt=-1)"), std::string::npos) << e.what();
  }
}

struct BadCase {
  std::string set;       ///< key=value applied to paper-baseline.yaml
  std::string expected;  ///< fragment of the error
};

class MalformedScenario : public ::testing::TestWithParam<BadCase> {};

TEST_P(MalformedScenario, IsRejectedWithItsOwnMessage) {
  const auto& c = GetParam();
  try {
    load_scenario(kBaseline, {parse_override(c.set)});
    FAIL() << "accepted: " << c.set;
  } catch (const ScenarioError& e) {
    std::string what = e.what();
    EXPECT_EQ(what.rfind(kBaseline, 0), 0u) << "the message must start with the file: " << what;
    // A value from the command line is blamed on it: "field (from --set key=value): ...".
    const std::string tag = " (from --set " + c.set + ")";
    if (const auto at = what.find(tag); at != std::string::npos) what.erase(at, tag.size());
    else if (c.expected.find("--set:") == std::string::npos) ADD_FAILURE() << "not blamed on --set: " << what;
    EXPECT_NE(what.find(c.expected), std::string::npos) << "for " << c.set << " got: " << what;
  }
}

TEST(Scenario, AnErrorInTheFileIsNotBlamedOnAnUnrelatedSet) {
  try {
    load_scenario_text("kairos: 1\ntime: {dt: -1}\n", "inline.yaml", {parse_override("learning.enabled=false")});
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    EXPECT_EQ(std::string(e.what()).find("from --set"), std::string::npos) << e.what();
  }
}

TEST(Scenario, AMissingFileIsNamedWithItsAbsolutePathAndTheReason) {
  try {
    load_scenario("no/such/kairos.yaml");
    FAIL() << "accepted";
  } catch (const ScenarioError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot open the scenario file " + (std::filesystem::current_path() / "no/such/kairos.yaml").string()),
              std::string::npos) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Corpus, MalformedScenario,
    ::testing::Values(
        BadCase{"learning.gamma1=1.2", "learning.gamma1: expected 0 < gamma1 < 1"},
        BadCase{"learning.gamma2=0.9", "learning.gamma2: expected 1 < gamma2"},
        BadCase{"graph.pinning=[0, 0, 0, 0]", "graph: the leader is not globally reachable"},
        BadCase{"graph.adjacency=[[0,0,0,1],[0,0,1,0],[0,1,0,0],[1,0,0,0]]", "follower(s) 2, 3"},
        BadCase{"graph.adjacency.0.0=1", "has a self-loop"},
        BadCase{"graph.adjacency.0.1=-1", "graph.adjacency[0][1]: expected a weight >= 0"},
        BadCase{"learning.foo=1", "learning.foo: unknown field"},
        BadCase{"bogus=1", "bogus: unknown field"},
        BadCase{"control.u_bar=[40]", "control.u_bar: expected 2 numbers, got 1"},
        BadCase{"control.u_bar=[40, -1]", "control.u_bar[1]: expected a number > 0"},
        BadCase{"time.dt=-0.01", "time.dt: expected a number > 0"},
        BadCase{"time.dt=abc", "time.dt: expected a number, got 'abc'"},
        BadCase{"time.dt=.nan", "time.dt: expected a finite number"},
        BadCase{"followers.1.id=1", "duplicate follower id 1"},
        BadCase{"followers.0.id=7", "followers[0].id: expected an id in 1..4"},
        BadCase{"followers.0.x0=[1, 2, 3]", "followers[0].x0: expected 4 numbers, got 3"},
        BadCase{"critic.basis=mlp", "critic.basis: expected one of gaussian, gaussian_bowl, quadratic"},
        BadCase{"critic.widths=[1, 2]", "critic.widths: expected 6 numbers, got 2"},
        BadCase{"critic.centres.2=[1, 2]", "critic.centres[2]: expected 4 numbers, got 2"},
        BadCase{"deadline.t_p=5", "deadline.t_p: the deadline must exceed"},
        BadCase{"learning.window=0.255", "learning.window: expected a positive multiple of time.dt"},
        BadCase{"attacks.0.target=9", "attacks[0].target: expected a follower id in 1..4"},
        BadCase{"learning.replay.selection=random", "learning.replay.selection: expected one of fifo, first, informative"},
        BadCase{"learning.enabled=maybe", "learning.enabled: expected true or false"},
        BadCase{"graph.adjacency=[[0,1],[1,0]]", "graph.adjacency: expected 4 rows, got 2"},
        BadCase{"leader.x0=[0, 0, 1]", "leader.x0: expected an even-length list"},
        BadCase{"time.horizon=1e12", "steps is more than the limit"},
        BadCase{"kairos=2", "kairos: schema version 1 is the only one"},
        BadCase{"cost.lambda_x=-1", "cost.lambda_x: expected a number >= 0 or auto"},
        BadCase{"deadline.allocation=1.5", "deadline.allocation: expected a number in (0, 1)"},
        BadCase{"followers.0.disturbance.channels=[[]]", "expected 2 channels"},
        BadCase{"plant.drift.model=foo", "plant.drift.model: expected one of paper_planar, damped_double_integrator"},
        BadCase{"learning.replay.capacity=0", "learning.replay.capacity: expected an integer in 1..100000"},
        BadCase{"learning.integrator.newton_iterations=2.5", "newton_iterations: expected an integer"},
        BadCase{"learning.excitation.amplitude=1", "learning.excitation.amplitude: only meaningful with kind: sines"},
        BadCase{"followers.0.disturbance.channels.0.0.kind=tan", "channels[0][0].kind: expected one of sin, cos"},
        BadCase{"followers.9=1", "--set: '9' is not an index of a list of 4"}),
    [](const ::testing::TestParamInfo<BadCase>& p) {
      std::string name = std::to_string(p.index) + "_";
      for (char c : p.param.set.substr(0, p.param.set.find('=')))
        name += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
      return name;
    });

TEST(Scenario, StructuralErrors) {
  auto expect = [](const std::string& text, const std::string& fragment) {
    try {
      load_scenario_text(text, "inline.yaml");
      FAIL() << "accepted: " << text;
    } catch (const ScenarioError& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect("a: [1,", "inline.yaml: not valid YAML");
  expect("[1, 2]", "inline.yaml: expected a YAML mapping at the top");
  std::string no_followers = read(kBaseline);
  no_followers.replace(no_followers.find("followers:"), 10, "others:");
  expect(no_followers, "followers: is required but missing");
  EXPECT_THROW(load_scenario("/nonexistent/kairos.yaml"), ScenarioError);
}

TEST(Scenario, AllErrorMessagesOfTheCorpusAreDistinct) {
  std::set<std::string> seen;
  for (const auto& c : {"learning.gamma1=1.2", "learning.gamma2=0.9", "time.dt=-0.01", "bogus=1", "kairos=2"}) {
    try {
      load_scenario(kBaseline, {parse_override(c)});
    } catch (const ScenarioError& e) {
      EXPECT_TRUE(seen.insert(e.what()).second) << e.what();
    }
  }
  EXPECT_EQ(seen.size(), 5u);
}

// deadline.formation_tolerance: the residual radius follows from the ||e|| a user accepts.
TEST(Scenario, AFormationToleranceSetsTheResidualRadius) {
  std::string text = read(kBaseline);
  const auto at = text.find("  residual_radius: 1.0");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, std::string("  residual_radius: 1.0").size(), "  formation_tolerance: 0.5");
  const Scenario s = load_scenario_text(text, "inline.yaml");
  ASSERT_TRUE(s.deadline.formation_tolerance.has_value());
  EXPECT_NEAR(s.deadline.residual_radius, 0.5 * s.graph.sigma_min_h(), 1e-12);
  EXPECT_LT(s.deadline.residual_radius / s.graph.sigma_min_h(), 0.5 + 1e-12);  // ||chi|| <= r keeps ||e|| <= 0.5
  try {
    load_scenario(kBaseline, {parse_override("deadline.formation_tolerance=0.5")});
    FAIL() << "radius and tolerance both accepted";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("not both"), std::string::npos) << e.what();
  }
}

// A quadratic_bowl critic has no centres: as the critic in charge from t = 0
// (no Gaussian basis at all) it loads, and its centres are not asked for.
TEST(Scenario, AQuadraticBowlCriticNeedsNoCentres) {
  std::string text = read(kBaseline);
  const auto from = text.find("  basis: gaussian_bowl"), to = text.find("\ncost:");
  ASSERT_NE(from, std::string::npos);
  ASSERT_NE(to, std::string::npos);
  text.replace(from, to - from, "  basis: quadratic_bowl\n  normalisation: [5, 5, 3, 3]\n  initial_weights: [30, 20, 10]\n");
  const Scenario s = load_scenario_text(text, "quadratic-bowl.yaml");
  EXPECT_EQ(s.critic.basis, CriticSpec::Basis::QuadraticBowl);
  EXPECT_EQ(s.critic.size(), 3);
}

// A scenario file mounted from a ConfigMap can be empty for a moment (kairos/files.hpp).
TEST(WaitWhileEmpty, ReturnsOnceTheFileIsWrittenAndGivesUpOnOneThatStaysEmpty) {
  namespace fs = std::filesystem;
  const auto dir = fs::temp_directory_path() / ("kairos-wait-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto path = (dir / "scenario.yaml").string();
  std::ofstream(path).close();  // empty
  const auto t0 = std::chrono::steady_clock::now();
  std::thread writer([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    std::ofstream(path) << "name: x\n";
  });
  EXPECT_TRUE(kairos::wait_while_empty(path, std::chrono::seconds(10)));
  writer.join();
  EXPECT_GE(std::chrono::steady_clock::now() - t0, std::chrono::milliseconds(150)) << "it returned before the write";
  const auto empty = (dir / "empty.yaml").string();
  std::ofstream(empty).close();
  EXPECT_FALSE(kairos::wait_while_empty(empty, std::chrono::milliseconds(100)));
  EXPECT_TRUE(kairos::wait_while_empty((dir / "missing.yaml").string(), std::chrono::seconds(10)))
      << "a missing file is the loader's error to name, not a wait";
  fs::remove_all(dir);
}
