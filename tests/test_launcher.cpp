// kairos-launch's parts (tools/launch/) without DDS: the fault schedule on
// run time, --partition parsing, the processes' command lines, the option
// combinations refused, the Discovery Server's profile and the launcher's
// part of summary.json. The integration tests run the whole launcher.
#include <gtest/gtest.h>

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>
#include <vector>

#include "kairos/scenario.hpp"
#include "launch/options.hpp"
#include "launch/preflight.hpp"
#include "launch/report.hpp"
#include "launch/schedule.hpp"
#include "launch/supervisor.hpp"
#include "netns.hpp"
#include "kairos/dds/process.hpp"
#include "recording.hpp"

namespace kairos::tools {
namespace {

namespace fs = std::filesystem;

ProcessFault kill_agent(int id, double at, std::optional<double> restart_after) {
  ProcessFault f;
  f.process = ProcessFault::Process::Agent;
  f.agent = id;
  f.at = at;
  f.restart_after = restart_after;
  return f;
}

std::vector<std::string> kinds(const std::vector<ScheduledAction>& actions) {
  std::vector<std::string> out;
  for (const auto& a : actions) {
    const char* k = a.kind == ScheduledAction::Kind::Kill      ? "kill"
                    : a.kind == ScheduledAction::Kind::Restart ? "restart"
                    : a.kind == ScheduledAction::Kind::CutOff  ? "cut"
                                                               : "reconnect";
    out.push_back(std::string(k) + " " + a.process);
  }
  return out;
}

TEST(ProcessSchedule, KillsAtItsRunTimeOnceAndRestartsWhenTheProcessIsGone) {
  ProcessSchedule s({kill_agent(2, 1.0, 0.5)}, {}, 0.01);
  bool dead = false;
  auto is_dead = [&](const std::string&) { return dead; };
  EXPECT_TRUE(s.due(-1, is_dead).empty());  // no clock yet
  EXPECT_TRUE(s.due(99, is_dead).empty());  // t = 0.99 s
  const auto at = s.due(100, is_dead);
  EXPECT_EQ(kinds(at), std::vector<std::string>{"kill kairos-agent-2"});
  EXPECT_EQ(at[0].agent, 2);
  EXPECT_TRUE(s.due(101, is_dead).empty());  // once
  EXPECT_TRUE(s.due(150, is_dead).empty());  // t = 1.5 s, but the process has not died yet
  dead = true;
  EXPECT_EQ(kinds(s.due(151, is_dead)), std::vector<std::string>{"restart kairos-agent-2"});
  EXPECT_TRUE(s.due(152, is_dead).empty());
  const auto e = s.events();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0]["killed_at_step"], 100);
  EXPECT_EQ(e[0]["restarted_at_step"], 151);
}

TEST(ProcessSchedule, AKillOfAProcessNotRunningWaitsAndAKillWithoutRestartStaysDead) {
  ProcessSchedule s({kill_agent(3, 0.5, std::nullopt)}, {}, 0.01);
  EXPECT_TRUE(s.due(60, [](const std::string&) { return true; }).empty());  // not running: nothing to kill yet
  EXPECT_EQ(kinds(s.due(61, [](const std::string&) { return false; })), std::vector<std::string>{"kill kairos-agent-3"});
  EXPECT_TRUE(s.due(10000, [](const std::string&) { return true; }).empty());
  EXPECT_TRUE(s.events()[0]["restarted_at_step"].is_null());
}

TEST(ProcessSchedule, APartitionCutsOffAndReconnectsOnRunTime) {
  ProcessSchedule s({}, {parse_partition("kairos-agent-2:5:8")}, 0.01);
  auto alive = [](const std::string&) { return false; };
  EXPECT_TRUE(s.due(499, alive).empty());
  EXPECT_EQ(kinds(s.due(500, alive)), std::vector<std::string>{"cut kairos-agent-2"});
  EXPECT_TRUE(s.due(799, alive).empty());
  EXPECT_EQ(kinds(s.due(800, alive)), std::vector<std::string>{"reconnect kairos-agent-2"});
  const auto e = s.events();
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0]["event"], "partitioned");
  EXPECT_EQ(e[0]["down_at_step"], 500);
  EXPECT_EQ(e[0]["up_at_step"], 800);
}

TEST(Partition, BadTextIsRefusedWithTheExpectedForm) {
  const auto p = parse_partition("kairos-agent-2:5:8.5");
  EXPECT_EQ(p.name, "kairos-agent-2");
  EXPECT_EQ(p.from, 5.0);
  EXPECT_EQ(p.to, 8.5);
  for (const char* bad : {"kairos-agent-2", "kairos-agent-2:5", ":1:2", "a:x:2", "a:1:2s"}) {
    try {
      parse_partition(bad);
      ADD_FAILURE() << bad << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find("expected NAME:FROM:TO"), std::string::npos) << e.what();
    }
  }
  EXPECT_THROW(parse_partition("a:8:5"), std::invalid_argument);
  EXPECT_THROW(parse_partition("a:-1:5"), std::invalid_argument);
}

const Scenario& paper() {
  static const Scenario s = load_scenario(std::string(KAIROS_SOURCE_DIR) + "/deploy/scenarios/paper.yaml");
  return s;
}

std::string arg_after(const Child& c, const std::string& flag) {
  const auto it = std::find(c.argv.begin(), c.argv.end(), flag);
  return it == c.argv.end() || it + 1 == c.argv.end() ? "(none)" : *(it + 1);
}

TEST(Plan, EveryProcessOfTheScenarioWithTheSameRunArguments) {
  LaunchOptions o;
  o.domain = 42;
  o.mode = "realtime";
  const auto children = plan_processes(o, paper(), "/opt/k", "/run/s.yaml", "/run", 1.5, 77, "");
  std::vector<std::string> names;
  for (const auto& c : children) names.push_back(c.name);
  std::vector<std::string> expected{"kairos-plant", "kairos-leader"};
  if (paper().has_attacker()) expected.push_back("kairos-attacker");
  for (int i = 1; i <= paper().followers_count(); ++i) expected.push_back("kairos-agent-" + std::to_string(i));
  EXPECT_EQ(names, expected);
  for (const auto& c : children) {
    EXPECT_EQ(arg_after(c, "--domain"), "42") << c.name;
    EXPECT_EQ(arg_after(c, "--run-id"), "77") << c.name;
    EXPECT_EQ(arg_after(c, "--scale"), "1.5") << c.name;
    EXPECT_EQ(arg_after(c, "--mode"), "realtime") << c.name;
    EXPECT_EQ(arg_after(c, "--security"), "off") << c.name;
    EXPECT_EQ(arg_after(c, "--scenario"), "/run/s.yaml") << c.name;
  }
  EXPECT_EQ(children.back().argv[0], "/opt/k/kairos-agent");
  EXPECT_EQ(arg_after(children.back(), "--id"), std::to_string(paper().followers_count()));
  const auto secure = plan_processes(o, paper(), "/opt/k", "/run/s.yaml", "/run", 1.5, 77, "/run/security");
  EXPECT_EQ(arg_after(secure[0], "--security"), "/run/security");
  EXPECT_EQ(arg_after(children[0], "--realtime-priority"), "(none)");  // normal scheduling unless asked
  // The plant, which paces the run, one above the agents; the attacker, whose
  // samples the plant needs only at the period's end, and the leader, which
  // publishes a period ahead in real time, one below once the run is under
  // way (at the agents' level through the start-up).
  ASSERT_TRUE(paper().has_attacker());
  EXPECT_EQ(arg_after(children[1], "--settled-priority"), "(none)");
  for (int base : {40, 1, 99}) {
    o.realtime_priority = base;
    for (const auto& c : plan_processes(o, paper(), "/opt/k", "/run/s.yaml", "/run", 1.5, 77, "")) {
      const bool settles = c.name == "kairos-attacker" || c.name == "kairos-leader";
      EXPECT_EQ(arg_after(c, "--realtime-priority"), std::to_string(c.name == "kairos-plant" ? std::min(99, base + 1) : base))
          << c.name << " at " << base;
      EXPECT_EQ(arg_after(c, "--settled-priority"), settles && base > 1 ? std::to_string(base - 1) : "(none)")
          << c.name << " at " << base;
    }
  }
  // Lockstep: the leader answers tick k with x0(k), on the critical path, and keeps the agents' level.
  o.mode = "lockstep";
  o.realtime_priority = 40;
  for (const auto& c : plan_processes(o, paper(), "/opt/k", "/run/s.yaml", "/run", 1.5, 77, ""))
    EXPECT_EQ(arg_after(c, "--settled-priority"), c.name == "kairos-attacker" ? "39" : "(none)") << c.name << " in lockstep";
}

TEST(Plan, RealtimePriorityAutoIsFiftyInRealTimeWhereAllowedAndNormalOtherwise) {
  LaunchOptions o;
  int asked = -1;
  const auto allowed = [&](int p) { asked = p; return std::string(); };
  const auto refused = [](int) { return std::string("SCHED_FIFO refused: Operation not permitted"); };
  o.mode = "realtime";
  EXPECT_EQ(o.realtime_priority_choice, "auto");  // the default
  EXPECT_EQ(resolve_realtime_priority(o, allowed), "");
  EXPECT_EQ(o.realtime_priority, kairos::tools::kDefaultRealtimePriority);
  EXPECT_EQ(asked, kairos::tools::kDefaultRealtimePriority);
  EXPECT_EQ(resolve_realtime_priority(o, refused), "SCHED_FIFO refused: Operation not permitted");
  EXPECT_EQ(o.realtime_priority, 0);  // the run goes on under normal scheduling
  o.mode = "lockstep";
  asked = -1;
  EXPECT_EQ(resolve_realtime_priority(o, allowed), "");
  EXPECT_EQ(o.realtime_priority, 0);
  EXPECT_EQ(asked, -1);  // lockstep: the host is not even asked
  o.mode = "realtime";
  for (const char* given : {"0", "37"}) {
    o.realtime_priority_choice = given;
    EXPECT_EQ(resolve_realtime_priority(o, refused), "") << given;  // a number is used as given (the process says when refused)
    EXPECT_EQ(o.realtime_priority, std::stoi(given));
  }
}

TEST(Plan, TheDiscoveryServerComesFirstAndEveryProcessUsesItsProfile) {
  const auto dir = fs::temp_directory_path() / ("kairos-launch-test-" + std::to_string(getpid()));
  fs::create_directories(dir);
  auto children = plan_processes(LaunchOptions{}, paper(), "/opt/k", "s.yaml", dir.string(), 1.0, 20005, "");
  const std::string profile = add_discovery_server(children, dir.string(), 20005, false);
  EXPECT_EQ(children.front().name, "fast-discovery-server");
  EXPECT_TRUE(children.front().service);
  EXPECT_EQ(arg_after(children.front(), "-p"), "20005");  // 20000 + run id mod 20000
  for (std::size_t i = 1; i < children.size(); ++i) EXPECT_EQ(arg_after(children[i], "--transport"), profile);
  std::ifstream in(profile);
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(xml.find("<port>20005</port>"), std::string::npos);
  EXPECT_NE(xml.find("<address>127.0.0.1</address>"), std::string::npos);
  fs::remove_all(dir);
}

// summary.json's processes[].participant_renewals: the renewal lines of a
// process's own logs, its restarts' included, nobody else's.
TEST(Report, CountsAProcesssParticipantRenewalsAcrossItsRestarts) {
  const auto dir = fs::temp_directory_path() / ("kairos-renewal-logs-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const std::string renewed = std::string("[kairos-agent 3] [warning] agent 3 startup: no answer within 5 s from x; agent 3 ") +
                              dds::kParticipantRenewedLog + " (renewal 1: ...)\n";
  std::ofstream(dir / "kairos-agent-3.log") << "[info] started\n" << renewed << renewed << "[info] finished\n";
  std::ofstream(dir / "kairos-agent-3.restart-1.log") << renewed;
  std::ofstream(dir / "kairos-agent-4.log") << "[info] started\n[info] finished\n";
  EXPECT_EQ(participant_renewals(dir.string(), "kairos-agent-3"), 3);
  EXPECT_EQ(participant_renewals(dir.string(), "kairos-agent-4"), 0);
  EXPECT_EQ(participant_renewals(dir.string(), "kairos-leader"), 0);  // no log at all
  fs::remove_all(dir);
}

TEST(Plan, TheRecorderStartsFirstWithTheRunsArgumentsAndEndsAfterIt) {
  const auto dir = fs::temp_directory_path() / ("kairos-record-plan-" + std::to_string(getpid()));
  fs::create_directories(dir);
  LaunchOptions o;
  o.domain = 7;
  o.mode = "realtime";
  o.record = true;
  auto children = plan_processes(o, paper(), "/opt/k", "s.yaml", dir.string(), 1.0, 20005, "");
  const auto planned = children.size();
  // Real time is gated too: its topics are volatile, a late reader never gets the first steps.
  EXPECT_TRUE(add_recorder(children, o, paper(), "/opt/k", dir.string(), 20005, ""));
  ASSERT_EQ(children.size(), planned + 1);
  EXPECT_NE(arg_after(children.front(), "--gate"), "(none)");
  const Child& rec = children.front();
  EXPECT_EQ(rec.name, "kairos-record");
  EXPECT_EQ(rec.argv[0], "/opt/k/kairos-record");
  EXPECT_TRUE(rec.service && rec.ends_after_run);  // its end is no failure of the run; it is let finish
  EXPECT_FALSE(rec.ready_marker.empty());
  EXPECT_EQ(arg_after(rec, "--out"), recording_path(dir.string()));
  EXPECT_EQ(arg_after(rec, "--run-id"), "20005");
  EXPECT_EQ(arg_after(rec, "--domain"), "7");
  EXPECT_EQ(arg_after(rec, "--mode"), "realtime");
  EXPECT_EQ(arg_after(rec, "--followers"), std::to_string(paper().followers_count()));
  EXPECT_EQ(arg_after(rec, "--topics"), "(none)");
  EXPECT_EQ(arg_after(rec, "--security"), "(none)");
  // With the Discovery Server, the recorder is its client too.
  const std::string profile = add_discovery_server(children, dir.string(), 20005, false);
  EXPECT_EQ(arg_after(children[1], "--transport"), profile);
  // Secure: the read-only observer identity; chosen topics passed on; a pattern matching nothing refused.
  o.record_topics = {"kairos/agent/*/cmd", "kairos/clock"};
  std::vector<Child> secure;
  add_recorder(secure, o, paper(), "/opt/k", dir.string(), 1, "/run/security");
  EXPECT_EQ(arg_after(secure[0], "--security"), "/run/security");
  EXPECT_EQ(arg_after(secure[0], "--identity"), "observer");
  EXPECT_EQ(arg_after(secure[0], "--topics"), "kairos/agent/*/cmd,kairos/clock");
  o.record_topics = {"kairos/agent/*/command"};
  EXPECT_THROW(add_recorder(secure, o, paper(), "/opt/k", dir.string(), 1, ""), std::invalid_argument);
  fs::remove_all(dir);
}

TEST(Plan, ALockstepRecorderGatesTheStartOnEveryWriterItRecords) {
  const auto dir = fs::temp_directory_path() / ("kairos-record-gate-" + std::to_string(getpid()));
  fs::create_directories(dir);
  LaunchOptions o;
  o.record = true;
  const int n = paper().followers_count();
  auto children = plan_processes(o, paper(), "/opt/k", "s.yaml", dir.string(), 1.0, 3, "");
  ASSERT_TRUE(add_recorder(children, o, paper(), "/opt/k", dir.string(), 3, ""));
  const std::string gate = arg_after(children.front(), "--gate");
  auto has = [&](const std::string& t) { return ("," + gate + ",").find("," + t + ",") != std::string::npos; };
  EXPECT_TRUE(has("kairos/leader/state"));
  for (int i = 1; i <= n; ++i) {
    for (const auto& t : {"kairos/plant/state/", "kairos/attack/"}) EXPECT_TRUE(has(t + std::to_string(i))) << t << i;
    for (const auto& t : {"/status", "/cmd"}) EXPECT_TRUE(has("kairos/agent/" + std::to_string(i) + t)) << i << t;
    EXPECT_FALSE(has("kairos/agent/" + std::to_string(i) + "/report"));  // written at the end, kept for late readers
  }
  EXPECT_FALSE(has("kairos/clock"));  // the clock is what the gate holds back
  EXPECT_EQ(std::count(gate.begin(), gate.end(), ',') + 1, 1 + 4 * n);
  wait_for_clock_readers(children, 2);
  EXPECT_EQ(arg_after(children[1], "--clock-readers"), "2");
  EXPECT_EQ(children[1].name, "kairos-plant");
  // Only recorded topics are gated; without the clock there is nothing to gate on.
  o.record_topics = {"kairos/agent/*/cmd", "kairos/clock"};
  std::vector<Child> some;
  ASSERT_TRUE(add_recorder(some, o, paper(), "/opt/k", dir.string(), 3, ""));
  const std::string some_gate = arg_after(some[0], "--gate");
  EXPECT_EQ(std::count(some_gate.begin(), some_gate.end(), ',') + 1, n);
  o.record_topics = {"kairos/agent/*/cmd"};
  std::vector<Child> no_clock;
  EXPECT_FALSE(add_recorder(no_clock, o, paper(), "/opt/k", dir.string(), 3, ""));
  fs::remove_all(dir);
}

TEST(Options, CombinationsThatCannotWorkAreRefusedSayingWhy) {
  LaunchOptions o;
  EXPECT_EQ(invalid_combination(o, true), "--out is required");
  o.out = "runs/x";
  EXPECT_EQ(invalid_combination(o, false), "");
  o.partitions = {"kairos-agent-2:5:8"};
  EXPECT_EQ(invalid_combination(o, true), "--partition needs --isolation netns");
  o.isolation = "netns";
  EXPECT_EQ(invalid_combination(o, false), "--isolation netns needs root (it creates network namespaces)");
  EXPECT_EQ(invalid_combination(o, true), "");
  o.transport = "shm";
  EXPECT_NE(invalid_combination(o, true).find("shared memory does not cross network namespaces"), std::string::npos);
  LaunchOptions e;
  e.out = "deploy/out";
  e.emit = "compose";
  e.record = true;
  EXPECT_NE(invalid_combination(e, true).find("--record with --emit"), std::string::npos);
}

TEST(Preflight, SecurityWithTheDiscoveryServerIsRefusedBeforeAnythingStarts) {
  LaunchOptions o;
  o.secure = true;
  o.discovery = "server";
  EXPECT_TRUE(security_on(o, paper()));
  EXPECT_THROW(prepare_security(o, paper(), "/nonexistent"), std::invalid_argument);
  o.secure = false;
  EXPECT_EQ(prepare_security(o, paper(), "/nonexistent"), "");  // off: nothing made, nothing checked
  const auto ids = identities_needed(paper());
  EXPECT_EQ(static_cast<int>(ids.size()), 3 + (paper().has_attacker() ? 1 : 0) + paper().followers_count());
}

TEST(Report, TheLauncherAddsItsFieldsToWhatThePlantWrote) {
  const auto dir = fs::temp_directory_path() / ("kairos-report-test-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "summary.json") << R"({"verdict": "deadline met", "first_step_unix_s": 1000.5})";
  std::vector<Child> children(2);
  children[0].name = "kairos-plant";
  children[0].pid = 11;
  children[0].status = 0;  // exit 0
  children[1].name = "kairos-agent-1";
  children[1].pid = 12;
  children[1].status = 9;  // killed by SIGKILL, not expected
  ProcessSchedule schedule({}, {}, 0.01);
  LaunchOptions o;
  RunOutcome r;
  r.failure = "kairos-agent-1 (pid 12) killed by signal 9 (Killed)";
  r.start_unix_s = 1000.0;
  r.wall_s = 3.0;
  const auto s = finish_summary(o, dir.string(), children, schedule, r);
  EXPECT_EQ(s["verdict"], "FAILED: " + r.failure);
  EXPECT_DOUBLE_EQ(s["launch_to_first_step_s"].get<double>(), 0.5);
  ASSERT_EQ(s["processes"].size(), 2u);
  EXPECT_EQ(s["processes"][0]["exit_status"], "exit 0");
  EXPECT_TRUE(s["processes"][0]["ok"].get<bool>());
  EXPECT_FALSE(s["processes"][1]["ok"].get<bool>());
  EXPECT_FALSE(s.contains("process_faults"));
  std::ifstream in(dir / "summary.json");
  EXPECT_EQ(nlohmann::json::parse(in)["verdict"], s["verdict"]);  // written back
  fs::remove_all(dir);
}

// A recording of steps `steps` of topic A and 0..2 of B; topics A and B asked for.
void write_recording(const fs::path& file, const std::vector<long long>& steps) {
  fs::remove(file);
  RecordingWriter w(file.string(), {{"topics", "kairos/a,kairos/b"}}, 1LL << 30);
  for (long long k : steps) w.add("kairos/a", k, k, 1, {1, 2});
  for (long long k : {0, 1, 2, 2}) w.add("kairos/b", k, k, 0, {3});  // a repeated step counts once
  w.commit();
}

TEST(Report, TheRecordingIsCompleteOnlyWhenItHoldsEveryStepALinkAccepted) {
  const auto dir = fs::temp_directory_path() / ("kairos-recording-report-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const auto file = dir / "bus.sqlite";
  const auto summary = nlohmann::json::parse(R"({
    "plant_links": [{"topic": "kairos/a", "accepted": 3}],
    "agents": [{"bus": {"links": [{"topic": "kairos/b", "accepted": 2}, {"topic": "kairos/a", "accepted": 4}]}}]})");
  Child rec;
  rec.name = "kairos-record";
  rec.status = 0;  // exit 0
  write_recording(file, {0, 1, 2, 3});
  auto r = recording_report(file.string(), summary, rec);
  EXPECT_TRUE(r["complete"].get<bool>()) << r.dump();
  EXPECT_EQ(r["samples"], 8);
  EXPECT_EQ(r["topics"]["kairos/a"]["accepted_by_a_link"], 4);  // the most of any link
  EXPECT_EQ(r["topics"]["kairos/b"]["steps"], 3);
  EXPECT_EQ(r["topics"]["kairos/b"]["missed_at_least"], 0);
  write_recording(file, {0, 2});  // a link accepted 4 steps of kairos/a; 2 are held
  r = recording_report(file.string(), summary, rec);
  EXPECT_FALSE(r["complete"].get<bool>());
  EXPECT_EQ(r["topics"]["kairos/a"]["missed_at_least"], 2);
  EXPECT_EQ(r["missed_at_least"], 2);
  write_recording(file, {0, 1, 2, 3});
  rec.status = 6 << 8;  // exit 6: the recorder stopped (its file full)
  EXPECT_FALSE(recording_report(file.string(), summary, rec)["complete"].get<bool>());
  rec.status = 0;
  EXPECT_TRUE(recording_report((dir / "none.sqlite").string(), summary, rec).contains("error"));
  std::ofstream(dir / "junk.sqlite") << "not a recording";
  const auto junk = recording_report((dir / "junk.sqlite").string(), summary, rec);
  EXPECT_TRUE(junk.contains("error"));
  EXPECT_FALSE(junk["complete"].get<bool>());
  fs::remove_all(dir);
}

TEST(Supervisor, AServiceThatEndsAfterTheRunIsWaitedForThenStoppedGently) {
  const auto dir = fs::temp_directory_path() / ("kairos-services-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::vector<Child> c(2);
  c[0].name = "ends";  // ends by itself within the grace: exit 0, not signalled
  c[0].argv = {"/bin/sh", "-c", "echo ready now; sleep 0.3"};
  c[0].ready_marker = "ready ";
  c[1].name = "lingers";  // never ends by itself: SIGTERM after the grace
  c[1].argv = {"/bin/sh", "-c", "exec sleep 30"};
  for (auto& x : c) x.service = x.ends_after_run = true;
  Supervisor sup(c, dir.string(), nullptr);
  sup.spawn_all(std::chrono::milliseconds(0));
  EXPECT_EQ(last_marked(sup.log_path(sup.children()[0]), "ready "), "now");  // the next one started after the marker
  sup.let_services_end(std::chrono::milliseconds(1500));
  EXPECT_FALSE(sup.any_alive());
  EXPECT_EQ(sup.children()[0].describe(), "exit 0");
  EXPECT_EQ(sup.children()[1].describe(), "killed by signal 15 (Terminated)");
  fs::remove_all(dir);
}

TEST(Supervisor, LogTailKeepsTheLastLinesPrefixed) {
  const auto path = fs::temp_directory_path() / ("kairos-tail-" + std::to_string(getpid()) + ".log");
  {
    std::ofstream out(path);
    for (int i = 1; i <= 10; ++i) out << "line " << i << "\n";
  }
  EXPECT_EQ(log_tail(path.string(), 2), "  | line 9\n  | line 10\n");
  EXPECT_EQ(log_tail("/nonexistent/log", 3), "");
  fs::remove(path);
}

TEST(Supervisor, TheLatestProgressLineOfALog) {
  const auto path = fs::temp_directory_path() / ("kairos-progress-" + std::to_string(getpid()) + ".log");
  {
    std::ofstream out(path);
    out << "[12:00:00] [kairos-plant] [info] progress: step 500 of 6000\n[12:00:01] [warning] something\n"
        << "[12:00:05] [kairos-plant] [info] progress: step 1000 of 6000\n";
  }
  EXPECT_EQ(last_marked(path.string(), "progress: "), "step 1000 of 6000");
  EXPECT_EQ(last_marked(path.string(), "nothing: "), "");
  fs::remove(path);
}

TEST(Supervisor, AMissingExecutableIsNamedBeforeAnythingStarts) {
  std::vector<Child> c(1);
  c[0].name = "kairos-plant";
  c[0].argv = {"/nonexistent/kairos-plant"};
  try {
    Supervisor s(c, "/tmp", nullptr);
    ADD_FAILURE() << "accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "cannot find /nonexistent/kairos-plant (build every target, or pass --bin-dir)");
  }
}

}  // namespace
}  // namespace kairos::tools

// The kernel's one IPv4 neighbour table for every namespace (tools/netns.hpp):
// 35 namespaces (32 followers) need more than its default limit of 1024.
TEST(NeighbourTable, ThirtyFiveNamespacesOutgrowTheDefaultLimitAndSevenDoNot) {
  const kairos::tools::NeighbourLimits defaults{512, 1024};
  EXPECT_EQ(kairos::tools::neighbour_entries_needed(35), 35 * 38 + 35);
  EXPECT_EQ(kairos::tools::raised_neighbour_limits(7, 3, defaults), std::nullopt);  // the paper's 7 processes
  const auto raised = kairos::tools::raised_neighbour_limits(35, 3, defaults);
  ASSERT_TRUE(raised.has_value());
  EXPECT_GE(raised->gc_thresh3, 2 * (3 + kairos::tools::neighbour_entries_needed(35)));
  EXPECT_EQ(raised->gc_thresh3 & (raised->gc_thresh3 - 1), 0) << "a power of two";
  EXPECT_EQ(raised->gc_thresh3, 4096);
  EXPECT_EQ(raised->gc_thresh2, 2048);
}

TEST(NeighbourTable, LimitsAreNeverLoweredAndEntriesInUseCount) {
  // A host with a larger gc_thresh2 keeps it; entries of other namespaces count.
  const auto raised = kairos::tools::raised_neighbour_limits(7, 900, kairos::tools::NeighbourLimits{3000, 1024});
  ASSERT_TRUE(raised.has_value()) << "900 entries in use leave no room for two runs of 7 namespaces under 1024";
  EXPECT_EQ(raised->gc_thresh2, 3000);
  EXPECT_GT(raised->gc_thresh3, 1024);
  EXPECT_EQ(kairos::tools::raised_neighbour_limits(67, 0, kairos::tools::NeighbourLimits{512, 1 << 20}), std::nullopt);
}

// The run's processes announce less often as the run grows (process.hpp):
// every process then receives at most ~100 periodic announcements a second.
TEST(AnnouncementPeriod, GrowsWithTheRunBetweenATenthAndOneSecond) {
  using kairos::dds::announcement_period_for;
  EXPECT_DOUBLE_EQ(announcement_period_for(7), 0.1);  // the paper's run: as fast as a tool's
  EXPECT_DOUBLE_EQ(announcement_period_for(11), 0.1);
  EXPECT_DOUBLE_EQ(announcement_period_for(35), 0.34);
  EXPECT_DOUBLE_EQ(announcement_period_for(67), 0.66);
  EXPECT_DOUBLE_EQ(announcement_period_for(500), 1.0);
  for (int p = 2; p <= 101; ++p) EXPECT_LE((p - 1) / announcement_period_for(p), 100.0 + 1e-9) << p << " processes";
}

// --settled-priority (kairos-leader, kairos-attacker): every thread of the
// process, not only the caller, as Fast DDS's receive threads are the ones
// that wake in the millisecond the agents compute a step.
TEST(Process, TheSettledPriorityMovesEveryThreadOfTheProcess) {
  if (geteuid() != 0) GTEST_SKIP() << "SCHED_FIFO needs root";
  std::atomic<bool> done{false};
  std::atomic<int> started{0};
  std::vector<pid_t> tids(2, 0);
  std::vector<std::thread> threads;
  for (std::size_t i = 0; i < tids.size(); ++i)
    threads.emplace_back([&, i] {
      tids[i] = gettid();
      ++started;
      while (!done) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    });
  while (started < 2) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  tids.push_back(gettid());
  const bool settled = kairos::dds::settle_realtime_priority(3);
  std::vector<int> policies, priorities;
  for (pid_t t : tids) {
    sched_param p{};
    policies.push_back(sched_getscheduler(t));
    priorities.push_back(sched_getparam(t, &p) == 0 ? p.sched_priority : -1);
  }
  const sched_param normal{};
  for (pid_t t : tids) sched_setscheduler(t, SCHED_OTHER, &normal);  // the rest of the tests on the normal scheduler
  done = true;
  for (auto& t : threads) t.join();
  EXPECT_TRUE(settled);
  for (std::size_t i = 0; i < tids.size(); ++i) {
    EXPECT_EQ(policies[i], SCHED_FIFO) << "thread " << i;
    EXPECT_EQ(priorities[i], 3) << "thread " << i;
  }
}
