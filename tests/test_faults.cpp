// The fault model and the receiving end of a link: drop rates, delays,
// duplicates, reorders, freezes and corruptions do what faults.hpp says;
// the checks refuse every corruption; attack shapes; checkpoints restore
// exactly.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <unistd.h>

#include "kairos/attacker/attacker.hpp"
#include "kairos/dds/link.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/faults.hpp"
#include "kairos/scenario.hpp"
#include "kairos/sim/simulation.hpp"

using namespace kairos;
using namespace kairos::dds;

namespace {
const std::string kBaseline = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml";
const std::string kLearned = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml";

FaultSpec one(BusFault f, std::uint64_t seed = 3) {
  FaultSpec s;
  s.seed = seed;
  s.bus.push_back(f);
  return s;
}

BusFault fault(BusFault::Kind kind, double start, double duration) {
  BusFault f;
  f.kind = kind;
  f.topic = BusTopic::Status;
  f.source = 2;
  f.start = start;
  f.duration = duration;
  return f;
}

msg::Status status_at(const Scenario& s, long k, int follower = 2) {
  NeighbourStatus st{follower, Vec::Constant(s.n, 0.5 + static_cast<double>(k)), Vec::Ones(s.m), Vec::Ones(s.m),
                            Vec::Zero(s.m)};
  return to_message(st, 1, k, static_cast<double>(k) * s.time.dt);
}

LinkReceiver<msg::Status> receiver(const Scenario& s, const FaultSpec& f) {
  return LinkReceiver<msg::Status>("status/2", LinkModel(f, BusTopic::Status, 2, 1, s.time.dt),
                                   [&s](const msg::Status& m) { return check_status(m, s, 1, 2); }, s);
}
}  // namespace

TEST(LinkModel, IsTheIdentityWithoutFaults) {
  const LinkModel m(FaultSpec{}, BusTopic::Status, 2, 1, 0.01);
  EXPECT_TRUE(m.identity());
  for (long k : {0L, 1L, 500L}) {
    const auto d = m.deliveries(k);
    ASSERT_EQ(d.size(), 1u);
    EXPECT_EQ(d[0].source_step, k);
    EXPECT_FALSE(d[0].corruption);
  }
}

TEST(LinkModel, AppliesOnlyToItsTopicSourceAndReader) {
  BusFault f = fault(BusFault::Kind::Drop, 0.01, 10);
  f.reader = 3;
  EXPECT_FALSE(LinkModel(one(f), BusTopic::Status, 2, 3, 0.01).identity());
  EXPECT_TRUE(LinkModel(one(f), BusTopic::Status, 2, 1, 0.01).identity());  // other reader
  EXPECT_TRUE(LinkModel(one(f), BusTopic::Status, 4, 3, 0.01).identity());  // other source
  EXPECT_TRUE(LinkModel(one(f), BusTopic::Command, 2, 0, 0.01).identity());  // other topic
}

TEST(LinkModel, DropsAtTheScheduledRateAndOnlyInItsWindow) {
  BusFault f = fault(BusFault::Kind::Drop, 10.0, 50.0);
  f.probability = 0.2;
  const LinkModel m(one(f), BusTopic::Status, 2, 1, 0.01);
  long dropped = 0;
  for (long k = 1000; k < 6000; ++k) dropped += m.deliveries(k).empty();
  EXPECT_NEAR(static_cast<double>(dropped) / 5000.0, 0.2, 0.02);  // binomial sd 0.0057
  for (long k = 0; k < 1000; ++k) EXPECT_EQ(m.deliveries(k).size(), 1u) << k;
  // Another seed drops other steps.
  const LinkModel other(one(f, 4), BusTopic::Status, 2, 1, 0.01);
  long same = 0;
  for (long k = 1000; k < 6000; ++k) same += m.deliveries(k).empty() && other.deliveries(k).empty();
  EXPECT_LT(same, 400);  // independent: about 0.04 * 5000 = 200
}

TEST(LinkModel, DelayShiftsEverySampleOfTheWindow) {
  BusFault f = fault(BusFault::Kind::Delay, 1.0, 1.0);
  f.delay_steps = 4;
  const LinkModel m(one(f), BusTopic::Status, 2, 1, 0.01);
  EXPECT_EQ(m.max_delay(), 4);
  for (long k = 100; k < 104; ++k) EXPECT_TRUE(m.deliveries(k).empty()) << k;
  for (long k = 104; k < 200; ++k) {
    const auto d = m.deliveries(k);
    ASSERT_EQ(d.size(), 1u) << k;
    EXPECT_EQ(d[0].source_step, k - 4);
  }
  const auto end = m.deliveries(200);  // the window's last delayed sample and the first on time
  ASSERT_EQ(end.size(), 2u);
  EXPECT_EQ(end[0].source_step, 200);
  EXPECT_EQ(end[1].source_step, 196);
}

TEST(LinkReceiver, HoldsTheLastValueAndCountsEveryRefusal) {
  const Scenario s = load_scenario(kBaseline);
  BusFault c = fault(BusFault::Kind::Corrupt, 0.05, 0.05);  // steps 5..9
  auto rx = receiver(s, one(c));
  for (long k = 0; k < 20; ++k) {
    rx.offer(status_at(s, k));
    const bool fresh = rx.resolve(k);
    EXPECT_EQ(fresh, k < 5 || k >= 10) << k;
    ASSERT_TRUE(rx.latest());
    EXPECT_TRUE(std::isfinite(rx.latest()->shifted_state()[0]));
    EXPECT_EQ(rx.latest_step(), k >= 5 && k < 10 ? 4 : k);
  }
  EXPECT_EQ(rx.counters().rejected.at("not finite"), 5);
  EXPECT_EQ(rx.counters().held, 5);
}

// A link with no faults resolves step by step on a shortcut (its one
// delivery is step k as offered); a link whose only fault never fires (a drop
// with p = 0) takes the general path. The same offers (gaps, repeats, a
// second writer's forgery, a late start, a skipped resolve, an invalid sample)
// must give the same accepted samples and counters at every step.
TEST(LinkReceiver, WithoutFaultsItAcceptsWhatTheGeneralPathAccepts) {
  const Scenario s = load_scenario(kBaseline);
  BusFault never = fault(BusFault::Kind::Drop, 0.0, 100.0);
  never.probability = 0.0;
  auto fast = receiver(s, FaultSpec{});
  auto general = receiver(s, one(never));
  ASSERT_FALSE(LinkModel(one(never), BusTopic::Status, 2, 1, s.time.dt).identity());
  for (long k = 3; k < 40; ++k) {  // no sample before step 3: both start holding nothing
    for (auto* rx : {&fast, &general}) {
      if (k % 7 == 0) continue;  // the writer was silent
      auto m = status_at(s, k);
      if (k % 11 == 0) m.shifted_state()[1] = std::nan("");  // refused when offered
      if (k % 5 == 0) {
        auto forged = m;
        forged.shifted_state()[0] = 9.0;
        rx->offer(forged, 1);  // first: it wins, and the true one is a conflict
      }
      rx->offer(m, 0);
      if (k % 3 == 0) rx->offer(m, 0);  // a repeat before the step is decided
    }
    if (k % 13 == 0) continue;  // not resolved this step: the next resolve covers two steps
    ASSERT_EQ(fast.resolve(k), general.resolve(k)) << k;
    ASSERT_EQ(fast.latest() != nullptr, general.latest() != nullptr) << k;
    if (fast.latest()) {
      EXPECT_TRUE(*fast.latest() == *general.latest()) << k;
    }
    EXPECT_EQ(fast.latest_step(), general.latest_step()) << k;
    EXPECT_EQ(fast.counters().accepted, general.counters().accepted) << k;
    EXPECT_EQ(fast.counters().held, general.counters().held) << k;
    EXPECT_EQ(fast.counters().rejected, general.counters().rejected) << k;
    EXPECT_EQ(fast.newest_offered(), general.newest_offered()) << k;
  }
  EXPECT_GT(fast.counters().held, 0);
  EXPECT_GT(fast.counters().accepted, 20);
}

TEST(LinkReceiver, CountersSurviveACheckpointAndAddUpInTheNextIncarnation) {
  const Scenario s = load_scenario(kBaseline);
  auto before = receiver(s, one(fault(BusFault::Kind::Corrupt, 0.05, 0.05)));  // steps 5..9 refused
  for (long k = 0; k < 20; ++k) before.offer(status_at(s, k)), before.resolve(k);
  const auto saved = link_json("status/2", before.counters()).dump();  // what the checkpoint holds

  auto after = receiver(s, one(fault(BusFault::Kind::Corrupt, 0.25, 0.03)));  // steps 25..27 refused
  after.carry_counters(link_counters(nlohmann::json::parse(saved)));
  for (long k = 20; k < 30; ++k) after.offer(status_at(s, k)), after.resolve(k);
  EXPECT_EQ(after.counters().rejected.at("not finite"), 5 + 3);
  EXPECT_EQ(after.counters().held, 5 + 3);
  EXPECT_EQ(after.counters().accepted, 15 + 7);

  auto bad = nlohmann::json::parse(saved);
  bad["rejected"]["not finite"] = -1;
  EXPECT_THROW(link_counters(bad), std::invalid_argument);
  bad.erase("held");
  EXPECT_THROW(link_counters(bad), std::invalid_argument);
}

TEST(LinkReceiver, EveryCorruptionIsRefusedWithItsReason) {
  const Scenario s = load_scenario(kBaseline);
  using C = BusFault::Corruption;
  const std::map<C, std::string> expected{{C::NaN, "not finite"},        {C::PosInf, "not finite"},
                                          {C::NegInf, "not finite"},     {C::OutOfRange, "out of range"},
                                          {C::WrongStep, "from the future"}, {C::WrongSource, "wrong source"},
                                          {C::WrongRun, "wrong run"}};
  for (const auto& [corruption, reason] : expected) {
    BusFault f = fault(BusFault::Kind::Corrupt, 0.01, 0.01);
    f.corruption = corruption;
    auto rx = receiver(s, one(f));
    rx.offer(status_at(s, 0));
    rx.resolve(0);
    rx.offer(status_at(s, 1));
    EXPECT_FALSE(rx.resolve(1)) << corruption_name(corruption);
    EXPECT_EQ(rx.latest_step(), 0);
    ASSERT_EQ(rx.counters().rejected.size(), 1u) << corruption_name(corruption);
    EXPECT_EQ(rx.counters().rejected.begin()->first, reason) << corruption_name(corruption);
  }
}

TEST(LinkReceiver, DuplicatesReordersAndFreezes) {
  const Scenario s = load_scenario(kBaseline);
  {  // duplicate: the second copy is refused
    auto rx = receiver(s, one(fault(BusFault::Kind::Duplicate, 0.01, 0.02)));
    for (long k = 0; k < 4; ++k) rx.offer(status_at(s, k)), rx.resolve(k);
    EXPECT_EQ(rx.counters().rejected.at("duplicate"), 2);
    EXPECT_EQ(rx.counters().accepted, 4);
  }
  {  // reorder: step 1 arrives after step 2 and is superseded; nothing new at step 1
    auto rx = receiver(s, one(fault(BusFault::Kind::Reorder, 0.01, 0.02)));
    std::vector<bool> fresh;
    for (long k = 0; k < 4; ++k) rx.offer(status_at(s, k)), fresh.push_back(rx.resolve(k));
    EXPECT_EQ(fresh, (std::vector<bool>{true, false, true, true}));
    EXPECT_EQ(rx.counters().rejected.at("superseded"), 1);
  }
  {  // freeze: the window's first payload, with the current stamps; validation cannot tell
    auto rx = receiver(s, one(fault(BusFault::Kind::Freeze, 0.02, 0.03)));
    for (long k = 0; k < 6; ++k) {
      rx.offer(status_at(s, k));
      EXPECT_TRUE(rx.resolve(k));
      const double expected = 0.5 + static_cast<double>(k >= 2 && k < 5 ? 2 : k);
      EXPECT_EQ(rx.latest()->shifted_state()[0], expected) << k;
      EXPECT_EQ(rx.latest_step(), k);
    }
    EXPECT_TRUE(rx.counters().rejected.empty());
  }
}

TEST(LinkReceiver, ASecondWriterWithOtherContentIsAConflict) {
  const Scenario s = load_scenario(kBaseline);
  auto rx = receiver(s, FaultSpec{});
  auto forged = status_at(s, 0);
  forged.shifted_state()[0] = 7.0;
  rx.offer(forged, 1);
  rx.offer(status_at(s, 0), 0);
  rx.offer(status_at(s, 0), 0);  // a repeat of the same writer is not a conflict
  ASSERT_TRUE(rx.resolve(0));
  EXPECT_EQ(rx.latest()->shifted_state()[0], 7.0);  // first come: the forgery wins without security
  EXPECT_EQ(rx.counters().rejected.at("conflicting writers"), 1);
}

// offer() says whether a sample passed the check, whatever the link then
// does with it (the plant times every command that did, a late one too).
TEST(LinkReceiver, OfferSaysWhetherTheSamplePassedTheCheck) {
  const Scenario s = load_scenario(kBaseline);
  auto rx = receiver(s, FaultSpec{});
  EXPECT_TRUE(rx.offer(status_at(s, 0)));
  ASSERT_TRUE(rx.resolve(0));
  EXPECT_FALSE(rx.resolve(1));  // held: nothing of step 1 came
  EXPECT_TRUE(rx.offer(status_at(s, 1)));  // late: of a step already resolved, not kept
  EXPECT_FALSE(rx.has(1));
  auto bad = status_at(s, 2);
  bad.shifted_state()[0] = std::nan("");
  EXPECT_FALSE(rx.offer(bad));
  auto forged = status_at(s, 2);
  forged.shifted_state()[0] = 7.0;
  EXPECT_TRUE(rx.offer(status_at(s, 2), 0));
  EXPECT_TRUE(rx.offer(forged, 1));  // valid, but a conflict: refused as such
  EXPECT_EQ(rx.counters().rejected.at("not finite"), 1);
  EXPECT_EQ(rx.counters().rejected.at("conflicting writers"), 1);
}

// offer_checked() is offer() with the check's verdict given (kairos-sim
// checks a status once for all its readers): a failure is refused and
// counted by its reason, a pass is kept, and the link's own check is not run.
TEST(LinkReceiver, OfferCheckedUsesTheVerdictItIsGiven) {
  const Scenario s = load_scenario(kBaseline);
  int checks = 0;
  LinkReceiver<msg::Status> rx("status/2", LinkModel(FaultSpec{}, BusTopic::Status, 2, 1, s.time.dt),
                               [&](const msg::Status& m) { return ++checks, check_status(m, s, 1, 2); }, s);
  EXPECT_FALSE(rx.offer_checked(status_at(s, 0), "not finite: said by the caller"));
  EXPECT_FALSE(rx.has(0));
  EXPECT_EQ(rx.counters().rejected.at("not finite"), 1);
  EXPECT_TRUE(rx.offer_checked(status_at(s, 0), ""));
  EXPECT_TRUE(rx.has(0));
  EXPECT_EQ(checks, 0);
  EXPECT_TRUE(rx.offer(status_at(s, 1)));
  EXPECT_EQ(checks, 1);
}

// Real time (accept_late): a sample that comes after its step was resolved
// is used at the next resolve when nothing newer came, and counted as late;
// one older than what the reader holds is refused, a repeat ignored. Off (lockstep,
// kairos-sim) the late sample changes nothing.
TEST(LinkReceiver, AcceptsALateSampleAtTheNextStepInRealTime) {
  const Scenario s = load_scenario(kBaseline);
  for (const bool late_ok : {false, true}) {
    auto rx = receiver(s, FaultSpec{});
    if (late_ok) rx.accept_late();
    rx.offer(status_at(s, 0));
    ASSERT_TRUE(rx.resolve(0));
    EXPECT_FALSE(rx.resolve(1));           // held: step 1 has not come
    rx.offer(status_at(s, 1));             // late
    EXPECT_EQ(rx.resolve(2), late_ok);     // nothing of step 2: the late step 1, if accepted
    EXPECT_EQ(rx.latest_step(), late_ok ? 1 : 0);
    EXPECT_EQ(rx.counters().late, late_ok ? 1 : 0);
    rx.offer(status_at(s, 1));             // a repeat of what it holds: ignored
    rx.offer(status_at(s, 0));             // older than what it holds
    rx.offer(status_at(s, 3));
    rx.offer(status_at(s, 2));             // late, but step 3 is newer: not used
    ASSERT_TRUE(rx.resolve(3));
    EXPECT_EQ(rx.latest_step(), 3);
    EXPECT_EQ(rx.counters().late, late_ok ? 1 : 0);
    EXPECT_EQ(rx.counters().rejected.count("late"), late_ok ? 1u : 0u);
    EXPECT_EQ(rx.counters().accepted, late_ok ? 3 : 2);
  }
}

// Two writers' different late samples of one step: the first is used, the
// conflict counted, as for samples in time.
TEST(LinkReceiver, ALateSampleFromASecondWriterIsAConflict) {
  const Scenario s = load_scenario(kBaseline);
  auto rx = receiver(s, FaultSpec{});
  rx.accept_late();
  rx.offer(status_at(s, 0));
  rx.resolve(0), rx.resolve(1);
  auto forged = status_at(s, 1);
  forged.shifted_state()[0] = 7.0;
  rx.offer(status_at(s, 1), 0);
  rx.offer(forged, 1);
  rx.offer(forged, 1);  // counted once
  ASSERT_TRUE(rx.resolve(2));
  EXPECT_EQ(rx.latest()->shifted_state()[0], status_at(s, 1).shifted_state()[0]);
  EXPECT_EQ(rx.counters().rejected.at("conflicting writers"), 1);
}

// A late sample on a faulted link is used only where the link model would
// have delivered it unchanged at its own step.
TEST(LinkReceiver, ALateSampleMeetsTheLinksFaults) {
  const Scenario s = load_scenario(kBaseline);
  auto rx = receiver(s, one(fault(BusFault::Kind::Drop, 0.05, 0.05)));  // steps 5..9 dropped
  rx.accept_late();
  for (long k = 0; k <= 2; ++k) rx.offer(status_at(s, k)), rx.resolve(k);
  rx.resolve(3);
  rx.offer(status_at(s, 3));  // late, and step 3 is not dropped
  EXPECT_TRUE(rx.resolve(4));
  EXPECT_EQ(rx.latest_step(), 3);
  rx.resolve(5), rx.resolve(6);
  rx.offer(status_at(s, 6));  // late, and step 6 is dropped
  EXPECT_FALSE(rx.resolve(7));
  EXPECT_EQ(rx.latest_step(), 3);
  EXPECT_EQ(rx.counters().late, 1);
  EXPECT_EQ(rx.counters().rejected.at("late"), 1);
}

TEST(Checks, RefuseAStampThatDoesNotMatchItsStep) {
  const Scenario s = load_scenario(kBaseline);
  auto m = status_at(s, 10);
  EXPECT_EQ(check_status(m, s, 1, 2), "");
  m.stamp().t(0.2);
  EXPECT_EQ(reason_key(check_status(m, s, 1, 2)), "bad stamp");
  m = status_at(s, 10);
  m.input_diagonal()[0] = -1.0;
  EXPECT_EQ(reason_key(check_status(m, s, 1, 2)), "out of range");
  m = status_at(s, 10);
  m.last_command()[1] = s.control.u_bar(1);
  EXPECT_EQ(reason_key(check_status(m, s, 1, 2)), "out of range");
  m = status_at(s, 10);
  m.shifted_state().pop_back();
  EXPECT_EQ(reason_key(check_status(m, s, 1, 2)), "wrong size");
}

// Every check refuses each single violation, field by field and entry by
// entry: a valid sample is accepted on the checks' conditions alone (the
// messages are built only for a failing one), so a condition missing there
// would let the sample through. One valid message per type, then one fault
// at a time.
namespace {
using Field = std::vector<double>&;
/// What each violation is called, and how it spoils a valid message.
template <class M>
using Violations = std::vector<std::pair<std::string, std::function<void(M&)>>>;
template <class M>
void expect_each_violation_refused(const M& valid, const std::function<std::string(const M&)>& check,
                                   const Violations<M>& violations) {
  ASSERT_EQ(check(valid), "");
  for (const auto& [what, spoil] : violations) {
    M m = valid;
    spoil(m);
    EXPECT_NE(check(m), "") << what;
  }
}
// NaN and -inf in each entry of a vector field in turn, and a wrong size.
template <class M>
void add_vector_faults(Violations<M>& v, const std::string& name,
                       std::function<Field(M&)> field, std::size_t size) {
  for (std::size_t q = 0; q < size; ++q) {
    v.push_back({name + "[" + std::to_string(q) + "] NaN", [=](M& m) { field(m)[q] = std::nan(""); }});
    v.push_back({name + "[" + std::to_string(q) + "] inf", [=](M& m) { field(m)[q] = -INFINITY; }});
  }
  v.push_back({name + " too short", [=](M& m) { field(m).pop_back(); }});
  v.push_back({name + " too long", [=](M& m) { field(m).push_back(0.0); }});
}
template <class M>
void add_stamp_faults(Violations<M>& v, const Scenario& s) {
  v.push_back({"run id", [](M& m) { m.stamp().run_id(2); }});
  v.push_back({"negative step", [](M& m) { m.stamp().step(-1), m.stamp().t(-0.01); }});
  v.push_back({"step after the run", [&s](M& m) {
                 m.stamp().step(s.time.steps() + 1), m.stamp().t(static_cast<double>(s.time.steps() + 1) * s.time.dt);
               }});
  v.push_back({"t off its step", [](M& m) { m.stamp().t(m.stamp().t() + 1e-3); }});
  v.push_back({"t NaN", [](M& m) { m.stamp().t(std::nan("")); }});
}
// A state message's (State, LeaderState): the stamp, the source where it has
// one, and x entry by entry (not finite, beyond bus.state_bound), its size.
template <class M>
Violations<M> state_violations(const Scenario& s, const std::string& name) {
  Violations<M> v;
  add_stamp_faults(v, s);
  if constexpr (requires(M m) { m.follower(3); }) v.push_back({"source", [](M& m) { m.follower(3); }});
  add_vector_faults<M>(v, name, [](M& m) -> Field { return m.x(); }, static_cast<std::size_t>(s.n));
  const double bound = s.bus.state_bound;
  for (std::size_t q = 0; q < static_cast<std::size_t>(s.n); ++q)
    v.push_back({name + " beyond the bound", [=](M& m) { m.x()[q] = 1.5 * bound; }});
  return v;
}
}  // namespace

TEST(Checks, RefuseEachSingleViolationOfEveryMessage) {
  const Scenario s = load_scenario(kBaseline);
  const auto n = static_cast<std::size_t>(s.n), mm = static_cast<std::size_t>(s.m);
  const double bound = s.bus.state_bound;
  {
    Violations<msg::Status> v;
    add_stamp_faults(v, s);
    v.push_back({"source", [](msg::Status& m) { m.follower(3); }});
    add_vector_faults<msg::Status>(v, "shifted_state", [](msg::Status& m) -> Field { return m.shifted_state(); }, n);
    add_vector_faults<msg::Status>(v, "input_diagonal", [](msg::Status& m) -> Field { return m.input_diagonal(); }, mm);
    add_vector_faults<msg::Status>(v, "disturbance_diagonal", [](msg::Status& m) -> Field { return m.disturbance_diagonal(); }, mm);
    add_vector_faults<msg::Status>(v, "last_command", [](msg::Status& m) -> Field { return m.last_command(); }, mm);
    for (std::size_t q = 0; q < n; ++q)
      v.push_back({"shifted_state beyond the bound", [=](msg::Status& m) { m.shifted_state()[q] = -1.5 * bound; }});
    for (std::size_t q = 0; q < mm; ++q) {
      v.push_back({"input gain 0", [=](msg::Status& m) { m.input_diagonal()[q] = 0.0; }});
      v.push_back({"last command at -u_bar", [=, &s](msg::Status& m) { m.last_command()[q] = -s.control.u_bar(static_cast<Eigen::Index>(q)); }});
    }
    expect_each_violation_refused<msg::Status>(status_at(s, 10), [&s](const msg::Status& m) { return check_status(m, s, 1, 2); }, v);
  }
  {
    Violations<msg::Command> v;
    add_stamp_faults(v, s);
    v.push_back({"source", [](msg::Command& m) { m.follower(3); }});
    add_vector_faults<msg::Command>(v, "u", [](msg::Command& m) -> Field { return m.u(); }, mm);
    for (std::size_t q = 0; q < mm; ++q)
      v.push_back({"u at u_bar", [=, &s](msg::Command& m) { m.u()[q] = s.control.u_bar(static_cast<Eigen::Index>(q)); }});
    expect_each_violation_refused<msg::Command>(command_message(Vec(0.5 * s.control.u_bar), 2, 1, 10, 10 * s.time.dt),
                                                [&s](const msg::Command& m) { return check_command(m, s, 1, 2); }, v);
  }
  msg::State state;
  state.stamp(stamp(1, 10, 10 * s.time.dt)), state.follower(2), state.x(std::vector<double>(n, 0.5));
  expect_each_violation_refused<msg::State>(state, [&s](const msg::State& m) { return check_state(m, s, 1, 2); },
                                            state_violations<msg::State>(s, "x"));
  msg::LeaderState leader;
  leader.stamp(stamp(1, 10, 10 * s.time.dt)), leader.x(std::vector<double>(n, 0.5));
  expect_each_violation_refused<msg::LeaderState>(leader, [&s](const msg::LeaderState& m) { return check_leader(m, s, 1); },
                                                  state_violations<msg::LeaderState>(s, "x0"));
  msg::Attack attack;
  attack.stamp(stamp(1, 10, 10 * s.time.dt)), attack.follower(2), attack.u(std::vector<double>(mm, 3.0));
  {
    Violations<msg::Attack> v;
    add_stamp_faults(v, s);
    v.push_back({"source", [](msg::Attack& m) { m.follower(3); }});
    add_vector_faults<msg::Attack>(v, "u_a", [](msg::Attack& m) -> Field { return m.u(); }, mm);
    expect_each_violation_refused<msg::Attack>(attack, [&s](const msg::Attack& m) { return check_attack(m, s, 1, 2); }, v);
  }
}

// A command at or beyond u_bar is refused (the plant would apply it otherwise);
// one strictly inside is accepted.
TEST(Checks, RefuseACommandOutsideTheInputBound) {
  const Scenario s = load_scenario(kBaseline);
  const double dt = s.time.dt;
  Vec u = 0.5 * s.control.u_bar;
  EXPECT_EQ(check_command(command_message(u, 2, 1, 10, 10 * dt), s, 1, 2), "");
  u(1) = s.control.u_bar(1);
  EXPECT_EQ(reason_key(check_command(command_message(u, 2, 1, 10, 10 * dt), s, 1, 2)), "out of range");
  u(1) = -1.5 * s.control.u_bar(1);
  EXPECT_EQ(reason_key(check_command(command_message(u, 2, 1, 10, 10 * dt), s, 1, 2)), "out of range");
}

TEST(Attacker, ShapesFollowTheirFormulas) {
  const std::string yaml_base = [] {
    std::ifstream in(kBaseline);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  const Scenario s = load_scenario(kBaseline, {{"attacks", "[{target: 1, shape: constant, start: 2, stop: 4, value: [1.5, -2]},"
                                                           " {target: 2, shape: ramp, start: 1, slope: [0.5, 1], value: [1, 0]},"
                                                           " {target: 3, shape: random, start: 0, amplitude: [2, 0.5], seed: 9}]"}});
  const attacker::Attacker a(s);
  EXPECT_TRUE(a.injection(0, 1.99).isZero());
  EXPECT_TRUE(a.injection(0, 3.0).isApprox(Vec{{1.5, -2}}));
  EXPECT_TRUE(a.injection(0, 4.0).isZero());
  EXPECT_TRUE(a.injection(1, 3.0).isApprox(Vec{{2.0, 2.0}}));  // value + slope (t - start)
  double sum = 0, max0 = 0;
  for (int k = 0; k < 4000; ++k) {
    const Vec u = a.injection(2, k * 0.01);
    EXPECT_LE(std::abs(u(0)), 2.0);
    EXPECT_LE(std::abs(u(1)), 0.5);
    sum += u(0);
    max0 = std::max(max0, std::abs(u(0)));
    EXPECT_EQ(u, a.injection(2, k * 0.01));  // a function of the step only
  }
  EXPECT_NEAR(sum / 4000.0, 0.0, 0.1);  // uniform on [-2, 2]: sd of the mean 0.018
  EXPECT_GT(max0, 1.9);
}

TEST(Attacker, ReplayPlaysARecordedCommandStreamBack) {
  const std::string dir = ::testing::TempDir() + "/kairos-replay-" + std::to_string(::getpid());
  std::filesystem::create_directories(dir);
  const std::string csv = dir + "/telemetry.csv";
  {
    std::ofstream out(csv);
    out << "t,uc1_0,uc1_1\n";
    for (int k = 0; k <= 100; ++k) out << k * 0.01 << "," << k << "," << -k << "\n";
  }
  const Scenario s = load_scenario(kBaseline, {{"attacks", "[{target: 2, shape: replay, start: 0.5, file: '" + csv +
                                                           "', follower: 1, delay: 0.2, gain: 2}]"}});
  const attacker::Attacker a(s);
  EXPECT_TRUE(a.injection(1, 0.4).isZero());
  EXPECT_TRUE(a.injection(1, 0.7).isApprox(Vec{{100, -100}}));  // 2 * u_c1(0.5)
  EXPECT_TRUE(a.injection(1, 1.5).isZero());                    // past the recording
  EXPECT_THROW(load_scenario(kBaseline, {{"attacks", "[{target: 2, shape: replay, file: '" + csv + "', follower: 3}]"}}),
               ScenarioError);
  std::filesystem::remove_all(dir);
}

TEST(Checkpoint, RestoresExactlyAndRefusesAnotherFollower) {
  const Scenario s = load_scenario(kLearned, {{"time.horizon", "3"}});
  sim::Simulation sim(s, 0.5);
  sim.run([](const StepRecord&) {});
  const auto& a = sim.controllers()[1];
  const auto ck = a.checkpoint(300);
  ASSERT_GT(ck["off_policy_windows"].size(), 10u);
  agent::FollowerController b(s, 1, sim.design());
  b.restore(ck, true);
  EXPECT_EQ(b.checkpoint(300), ck);
  EXPECT_EQ(b.weights(), a.weights());
  agent::FollowerController c(s, 2, sim.design());
  EXPECT_THROW(c.restore(ck, true), std::invalid_argument);
  auto bad = ck;
  bad["weights"].push_back(1.0);
  EXPECT_THROW(b.restore(bad, true), std::invalid_argument);
  // Not contiguous: the Bellman window restarts.
  agent::FollowerController d(s, 1, sim.design());
  d.restore(ck, false);
  EXPECT_EQ(d.checkpoint(300)["window"]["count"], 0);
  EXPECT_EQ(d.checkpoint(300)["off_policy_windows"], ck["off_policy_windows"]);
}

TEST(Scenario, FaultEventsAreValidated) {
  auto err = [](const std::string& events) {
    try {
      load_scenario(kBaseline, {{"faults.events", events}});
    } catch (const ScenarioError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(err("[{kind: drop, topic: status, start: 0, duration: 1}]").find("step 0 is always fault-free"), std::string::npos);
  EXPECT_NE(err("[{kind: drop, topic: status, start: 1, duration: 1, probability: 1.5}]").find("probability"), std::string::npos);
  EXPECT_NE(err("[{kind: delay, topic: cmd, start: 1, duration: 1, steps: 0}]").find("1..1000"), std::string::npos);
  EXPECT_NE(err("[{kind: drop, topic: status, source: 1, reader: 3, start: 1, duration: 1}]").find("does not read"), std::string::npos);
  EXPECT_NE(err("[{kind: explode, topic: status, start: 1, duration: 1}]").find("expected one of"), std::string::npos);
  EXPECT_NE(err("[{kind: kill, process: agent, agent: 9, at: 3}]").find("follower id"), std::string::npos);
  EXPECT_NE(err("[{kind: spoof, topic: cmd, victim: 1, start: 1, duration: 1, bias: [50, 0]}]").find("u_bar"), std::string::npos);
  EXPECT_NE(err("[{kind: drop, topic: leader, source: 1, start: 1, duration: 1}]").find("no source"), std::string::npos);
  EXPECT_EQ(err("[{kind: drop, topic: status, start: 1, duration: 1, probability: 0.5}, {kind: kill, process: leader, at: 2, restart_after: 1}]"),
            "accepted");
}

TEST(Simulation, SpoofedStatusIsUsedAndCountedAsAConflict) {
  const Scenario clean = load_scenario(kBaseline, {{"time.horizon", "10"}});
  const Scenario spoofed = load_scenario(
      kBaseline, {{"time.horizon", "10"}, {"faults.events", "[{kind: spoof, topic: status, victim: 2, start: 2, duration: 3, bias: [3, 0, 0, 0]}]"}});
  sim::Simulation a(clean, 1.0), b(spoofed, 1.0);
  std::vector<StepRecord> ra, rb;
  a.run([&](const StepRecord& r) { ra.push_back(r); });
  b.run([&](const StepRecord& r) { rb.push_back(r); });
  EXPECT_EQ(ra[199].followers[0].chi, rb[199].followers[0].chi);  // before the spoof
  EXPECT_NE(ra[300].followers[0].chi, rb[300].followers[0].chi);  // a reader of 2 is fooled
  const auto m = b.messages();
  EXPECT_GT(m["rejected_by_reason"]["conflicting writers"].get<long>(), 0);
}
