// Independent oracles for the figures every summary reports: entry time and
// deadline verdict on hand-made trajectories, max |u|, the final formation
// error and chi(0) recomputed by separate code, and the hold_last fallback
// within and beyond hold_limit. The distributed-vs-in-process tests cannot
// catch a bug here: both sides run this code.
#include <gtest/gtest.h>

#include <cmath>

#include "kairos/plant/plant.hpp"
#include "kairos/scenario.hpp"
#include "kairos/summary.hpp"
#include "kairos/telemetry.hpp"

using namespace kairos;

namespace {

const std::string kBaseline = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml";

/// Records where every follower sits at offset + r(t) * d (d a fixed unit
/// direction in the position of every follower) and the leader at rest at 0:
/// chi_i = b_i r d, so ||chi|| = r ||b|| exactly; commands u(t).
struct Trajectory {
  Scenario s = load_scenario(kBaseline);
  std::vector<StepRecord> records(const std::function<double(double)>& r, const std::function<Vec(double, int)>& u,
                                  double horizon) const {
    std::vector<StepRecord> out;
    const long steps = std::lround(horizon / s.time.dt);
    for (long k = 0; k <= steps; ++k) {
      const double t = k * s.time.dt;
      StepRecord rec;
      rec.k = k;
      rec.t = t;
      rec.leader = Vec::Zero(s.n);
      for (int i = 0; i < s.followers_count(); ++i) {
        FollowerRecord f;
        f.x = s.followers[static_cast<std::size_t>(i)].offset;
        f.x(0) += r(t);
        f.command = u(t, i);
        f.attack = f.disturbance = Vec::Zero(s.m);
        f.chi = Vec::Zero(s.n);
        f.weights = Vec::Zero(s.critic.size());
        rec.followers.push_back(f);
      }
      out.push_back(rec);
    }
    return out;
  }
  double pinning_norm() const {
    double b2 = 0;
    for (int i = 0; i < s.followers_count(); ++i) b2 += s.graph.b(i) * s.graph.b(i);
    return std::sqrt(b2);
  }
  nlohmann::json summary(std::vector<StepRecord> recs) const {
    RunStatistics st(s, 0.0);
    for (auto& r : recs) st.add(r);
    std::vector<nlohmann::json> reports(static_cast<std::size_t>(s.followers_count()),
                                        nlohmann::json{{"critic_health", "healthy"}});
    return build_summary(s, 1.0, design_deadline(s), st, reports, 0.0);
  }
};

}  // namespace

TEST(SummaryOracles, EntryTimeAndDeadlineOnHandMadeTrajectories) {
  Trajectory tr;
  const double radius = tr.s.deadline.residual_radius, nb = tr.pinning_norm(), dt = tr.s.time.dt;
  auto zero = [&](double, int) { return Vec(Vec::Zero(tr.s.m)); };
  // ||chi|| = 10 nb e^{-t} / nb... i.e. r(t) = 10 e^{-t} / nb: inside the radius from t* = ln 10.
  const double tstar = std::log(10.0 / radius);
  auto s1 = tr.summary(tr.records([&](double t) { return 10.0 * std::exp(-t) / nb; }, zero, 6.0));
  const double expect = std::ceil(tstar / dt - 1e-9) * dt;  // the first step at or after t*
  EXPECT_NEAR(s1["entry_time_s"].get<double>(), expect, 1e-9);
  EXPECT_TRUE(s1["deadline_met"].get<bool>());
  EXPECT_NEAR(s1["chi_norm_initial"].get<double>(), 10.0, 1e-9);
  // Entry after T_p: a slow decay that enters at 1.5 T_p.
  const double tp = tr.s.deadline.t_p, slow = std::log(10.0) / (1.5 * tp);
  auto s2 = tr.summary(tr.records([&](double t) { return 10.0 * std::exp(-slow * t) / nb; }, zero, 2 * tp));
  ASSERT_FALSE(s2["entry_time_s"].is_null());
  EXPECT_NEAR(s2["entry_time_s"].get<double>(), 1.5 * tp, 2 * dt);
  EXPECT_FALSE(s2["deadline_met"].get<bool>());
  // Inside early, out again at 5 s for 0.3 s, then back: entry is after the excursion.
  auto s3 = tr.summary(tr.records([&](double t) { return (t < 1.0 || (t >= 5.0 && t < 5.3) ? 3.0 : 0.5) / nb; }, zero, 8.0));
  EXPECT_NEAR(s3["entry_time_s"].get<double>(), 5.3, 1e-9);
  EXPECT_TRUE(s3["deadline_met"].get<bool>());
  // Outside at the end: never entered.
  auto s4 = tr.summary(tr.records([&](double t) { return (t < 7.0 ? 0.5 : 2.0) / nb; }, zero, 8.0));
  EXPECT_TRUE(s4["entry_time_s"].is_null());
  EXPECT_FALSE(s4["deadline_met"].get<bool>());
}

TEST(SummaryOracles, MaxCommandAndFinalFormationErrorRecomputed) {
  Trajectory tr;
  const int N = tr.s.followers_count();
  // Commands: follower i, channel l: (i + 1) * 3 sin(t + l), and one spike of -37.5 on follower 3 at t = 1.23.
  auto u = [&](double t, int i) {
    Vec v(tr.s.m);
    for (int l = 0; l < tr.s.m; ++l) v(l) = (i + 1) * 3.0 * std::sin(t + l);
    if (i == 2 && std::abs(t - 1.23) < 1e-9) v(1) = -37.5;
    return v;
  };
  const auto recs = tr.records([](double t) { return 2.0 + t; }, u, 2.0);
  auto s = tr.summary(recs);
  EXPECT_DOUBLE_EQ(s["max_abs_u"].get<double>(), 37.5);
  EXPECT_TRUE(s["command_bound_held"].get<bool>());
  // Final ||e||: every follower at offset + (4, 0, 0, 0) from the leader at 0: sqrt(N) * 4.
  EXPECT_NEAR(s["formation_error_final"].get<double>(), std::sqrt(static_cast<double>(N)) * 4.0, 1e-12);
  // A command at u_bar breaks the bound.
  auto at_bound = [&](double t, int i) {
    Vec v = Vec::Zero(tr.s.m);
    if (i == 0 && t > 1.0) v(0) = tr.s.control.u_bar(0);
    return v;
  };
  auto b = tr.summary(tr.records([](double) { return 0.0; }, at_bound, 2.0));
  EXPECT_FALSE(b["command_bound_held"].get<bool>());
  EXPECT_NE(b["verdict"].get<std::string>().find("command bound was violated"), std::string::npos);
}

TEST(SummaryOracles, HoldLastWithinAndBeyondHoldLimit) {
  BusSpec bus;
  bus.silent_agent = BusSpec::SilentAgent::HoldLast;
  bus.hold_limit = 0.5;
  const double dt = 0.01;
  const Vec last{{3.0, -4.0}};
  // Last command at step 100: held up to 50 steps later, zero after.
  EXPECT_EQ(plant::silent_agent_command(bus, 2, &last, 100, 101, dt), last);
  EXPECT_EQ(plant::silent_agent_command(bus, 2, &last, 100, 150, dt), last);
  EXPECT_EQ(plant::silent_agent_command(bus, 2, &last, 100, 151, dt), Vec::Zero(2));
  EXPECT_EQ(plant::silent_agent_command(bus, 2, nullptr, -1, 5, dt), Vec::Zero(2));  // nothing to hold
  bus.silent_agent = BusSpec::SilentAgent::Zero;
  EXPECT_EQ(plant::silent_agent_command(bus, 2, &last, 100, 101, dt), Vec::Zero(2));
}

// The results table: a run with faults says what the bus refused, held and
// left silent; an interrupted run is not judged.
TEST(ResultsTable, SaysWhatTheBusRefusedHeldAndLeftSilent) {
  const nlohmann::json clean = {{"scale", 1.0}, {"messages", {{"rejected", 0}, {"held_steps", 0}}}, {"deadline_met", true}};
  nlohmann::json faulty = clean;
  faulty["messages"] = {{"rejected", 12}, {"held_steps", 30}};
  faulty["silent_agents"] = nlohmann::json::array({{{"agent", 2}, {"silent_steps", 5}}});
  EXPECT_EQ(summary_table({clean}).find("refused / held / silent"), std::string::npos);  // nothing to say
  const std::string t = summary_table({clean, faulty});
  EXPECT_NE(t.find("| refused / held / silent |"), std::string::npos) << t;
  EXPECT_NE(t.find("| 0 / 0 / none |"), std::string::npos) << t;
  EXPECT_NE(t.find("| 12 / 30 / agent 2 |"), std::string::npos) << t;
}

TEST(ResultsTable, AnInterruptedRunIsNotJudged) {
  const nlohmann::json stopped = {{"scale", 1.0}, {"completed", false}, {"interrupted_at_s", 3.12}, {"deadline_met", nullptr},
                                  {"critics_healthy", false}, {"verdict", "INTERRUPTED at step 312 of 6000 (t = 3.12 s)"}};
  const std::string t = summary_table({stopped});
  EXPECT_NE(t.find("| n/a: interrupted at 3.12 s |"), std::string::npos) << t;
  EXPECT_EQ(t.find("fell back"), std::string::npos) << t;
  EXPECT_EQ(t.find("| NO |"), std::string::npos) << t;
  nlohmann::json done = stopped;
  done["completed"] = true;
  done["deadline_met"] = false;
  EXPECT_NE(summary_table({done}).find("| NO |"), std::string::npos);  // a finished run is judged
}
