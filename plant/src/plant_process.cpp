// The kairos-plant process: the physical world and the clock of a Kairos run.
//
// Lockstep (default, DESIGN.md §3): for k = 0..steps it publishes clock(k)
// and state(k) of every follower, waits for cmd(k) of every agent, x0(k) of
// the leader and, when the scenario has attacks, u_a(k) of the attacker
// (every wait bounded by --step-timeout, a missing peer is reported by name
// and step), records the telemetry row and integrates to k+1.
//
// Real-time (--mode realtime): steps are paced by a steady clock at 1/Ts; the
// plant sleeps through each period, and at its end takes what came, applies
// the latest command of each agent (zero-order hold) and records its age and
// latency (state(k) written to cmd(k) delivered); nothing waits.
//
// A command or attack goes through its link (kairos/dds/link.hpp): checked,
// faulted as the scenario says. An agent whose command writer lost liveliness
// (DDS) is not waited for; with no new valid command the plant applies
// bus.silent_agent (zero, or hold the last one for at most bus.hold_limit)
// and reports every silent span. A missing attack sample applies no attack.
//
// At the end it collects every agent's report and writes summary.json.
#include "plant_process.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/deadline.hpp"
#include "kairos/dds/discovery.hpp"
#include "kairos/dds/inbox.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/plant/plant.hpp"
#include "kairos/files.hpp"
#include "kairos/process_names.hpp"
#include "kairos/summary.hpp"
#include "kairos/telemetry.hpp"

namespace fs = std::filesystem;
namespace msg = kairos::msg;
namespace kairos::dds {

namespace {

// The plant's participant, whose discovery `seen` names the readers its writers match.
ParticipantOptions plant_participant(const ProcessOptions& o, DiscoveryObserver& seen) {
  auto p = participant_options(o, process_names::kPlant, "plant");
  p.discovery_listener = &seen;
  return p;
}

class PlantProcess {
 public:
  PlantProcess(const ProcessOptions& o, const Scenario& s, int clock_readers)
      : o_(o), s_(s), N_(s.followers_count()), clock_readers_(clock_readers), realtime_(o.mode == "realtime"),
        seen_(topics::run_partition(o.run_id)), participant_(plant_participant(o, seen_)), lockstep_(waiter_, step_timeouts(o)),
        world_(s, o.scale) {
    const auto kind = realtime_ ? TopicKind::Latest : TopicKind::Stream;
    const auto run = o.run_id;
    clock_ = participant_.writer<msg::Clock, msg::ClockPubSubType>(topics::clock(), TopicKind::Stream);
    for (int i = 1; i <= N_; ++i) {
      states_.push_back(participant_.writer<msg::State, msg::StatePubSubType>(topics::plant_state(i), kind));
      commands_.emplace_back(participant_.reader<msg::Command, msg::CommandPubSubType>(topics::agent_command(i), kind),
                             LinkReceiver<msg::Command>(topics::agent_command(i), LinkModel(s.faults, BusTopic::Command, i, 0, s.time.dt),
                                                        [this, run, i](const msg::Command& m) { return check_command(m, s_, run, i); }, s));
      reports_.push_back(participant_.reader<msg::Report, msg::ReportPubSubType>(topics::agent_report(i), TopicKind::Report));
      if (reads_attacks())
        attacks_.emplace_back(participant_.reader<msg::Attack, msg::AttackPubSubType>(topics::attack(i), kind),
                              LinkReceiver<msg::Attack>(topics::attack(i), LinkModel(s.faults, BusTopic::Attack, i, 0, s.time.dt),
                                                        [this, run, i](const msg::Attack& m) { return check_attack(m, s_, run, i); }, s));
    }
    // The plant records the true leader: its link carries no faults.
    leader_ = std::make_unique<Inbox<msg::LeaderState>>(
        participant_.reader<msg::LeaderState, msg::LeaderStatePubSubType>(topics::leader_state(), kind),
        LinkReceiver<msg::LeaderState>(topics::leader_state(), LinkModel(FaultSpec{}, BusTopic::Leader, 0, 0, s.time.dt),
                                       [this, run](const msg::LeaderState& m) { return check_leader(m, s_, run); }, s));
    for (int i = 1; i <= N_; ++i) {
      awaited_.push_back({&commands_[static_cast<std::size_t>(i - 1)], "kairos-agent " + std::to_string(i) + " (cmd)",
                          "kairos-agent-" + std::to_string(i)});
      if (reads_attacks())
        awaited_.push_back({&attacks_[static_cast<std::size_t>(i - 1)], "kairos-attacker (attack/" + std::to_string(i) + ")",
                            "kairos-attacker"});
    }
    awaited_.push_back({leader_.get(), "kairos-leader (state)", "kairos-leader"});
    if (realtime_) {  // a command (or attack) after its period is used at the next step, as a held one
      for (auto& c : commands_) c.accept_late();
      for (auto& a : attacks_) a.accept_late();
      leader_->accept_late();
    }
  }

  int run() {
    const auto t0 = Clock::now();
    wait_for_peers();
    startup_s_ = std::chrono::duration<double>(Clock::now() - t0).count();
    first_step_unix_s_ = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
    spdlog::info("all peers matched after {:.3f} s; {} run of {} steps", startup_s_, o_.mode, s_.time.steps());
    fs::create_directories(o_.run_dir);
    TelemetryWriter telemetry((fs::path(o_.run_dir) / "telemetry.csv").string(), N_, s_.n, s_.m, s_.weight_columns());
    RunStatistics stats(s_, design_deadline(s_).lambda_x);
    const auto loop_start = Clock::now();
    loop_start_ = last_progress_ = loop_start;
    const long steps = s_.time.steps();
    const bool ok = realtime_ ? run_realtime(telemetry, stats) : run_lockstep(telemetry, stats);
    telemetry.close();
    const double loop_s = std::chrono::duration<double>(Clock::now() - loop_start).count();
    // Writers lost per topic during the run, as DDS reported them (liveliness
    // or unmatch), silent or not; counted before the stop lets everyone leave.
    nlohmann::json lost = nlohmann::json::object();
    for (auto& c : commands_)
      if (const long n = c.reader().liveliness_losses(); n > 0) lost[c.reader().topic()] = n;
    if (const long n = leader_->reader().liveliness_losses(); n > 0) lost[leader_->reader().topic()] = n;
    for (auto& a : attacks_)
      if (const long n = a.reader().liveliness_losses(); n > 0) lost[a.reader().topic()] = n;
    publish_clock(steps_done_, msg::CLOCK_STOP);
    auto reports = collect_reports();
    // Every reader of the last states and of the stop (a late one, like
    // kairos-record, too) acknowledges them before the writers go.
    acknowledge_before_leaving(participant_, "the last states or the stop were");
    auto summary = build_summary(s_, o_.scale, design_deadline(s_), stats, reports, loop_s);
    summary["mode"] = o_.mode;
    summary["run_id"] = o_.run_id;
    summary["completed"] = ok;
    summary["peer_wait_s"] = startup_s_;
    summary["first_step_unix_s"] = first_step_unix_s_;
    summary["steps_per_second"] = steps_done_ > 0 ? static_cast<double>(steps_done_) / loop_s : 0.0;
    std::map<std::string, long> plant_rejected = rejected_by_reason(commands_);
    for (const auto& [key, v] : rejected_by_reason(attacks_)) plant_rejected[key] += v;
    long plant_held = 0;
    for (const auto& c : commands_) plant_held += c.counters().held;
    summary["messages"] = message_summary(plant_rejected, plant_held, reports, lockstep_.repeats());
    // The plant's own links, one per topic it reads, with every writer DDS ever matched on it.
    nlohmann::json links = nlohmann::json::array();
    auto add = [&links](const auto& in) {
      auto j = link_json(in.reader().topic(), in.counters());
      j["writers_matched_total"] = in.reader().writers_matched_total();
      links.push_back(j);
    };
    for (const auto& c : commands_) add(c);
    for (const auto& a : attacks_) add(a);
    add(*leader_);
    summary["plant_links"] = links;
    summary["silent_agents"] = silent_.report(s_.time.dt, s_.bus);
    summary["writers_lost"] = lost;
    const auto leader_gaps = leader_silence_.report(s_.time.dt, s_.bus);
    summary["silent_leader"] = leader_gaps.empty() ? nlohmann::json(nullptr) : leader_gaps[0]["spans"];
    if (realtime_) summary["realtime"] = realtime_figures();
    if (!ok) {  // the deadline is not judged on a run that stopped early
      const double at = static_cast<double>(steps_done_) * s_.time.dt;
      char when[48];
      std::snprintf(when, sizeof when, " (t = %.2f s)", at);
      summary["verdict"] = "INTERRUPTED at step " + std::to_string(steps_done_) + " of " + std::to_string(steps) + when;
      summary["deadline_met"] = nullptr;
      summary["interrupted_at_s"] = at;
    }
    write_atomically((fs::path(o_.run_dir) / "summary.json").string(), summary.dump(2) + "\n");
    spdlog::info("{} ({} steps in {:.3f} s, {:.0f} steps/s)", summary["verdict"].get<std::string>(), steps_done_, loop_s,
                 summary["steps_per_second"].get<double>());
    return ok ? kExitOk : kExitInterrupted;
  }

 private:
  bool has_attacker() const { return s_.has_attacker(); }
  // The processes scheduled back at step k (faults.events kill with restart_after).
  std::set<std::string> returning_at(long k) const {
    std::set<std::string> out;
    for (const auto& f : s_.faults.process)
      if (f.restart_after && std::lround((f.at + *f.restart_after) / s_.time.dt) == k) out.insert(f.name());
    return out;
  }
  bool reads_attacks() const { return !s_.attacks.empty(); }

  // The start-up barrier: every input has its writer, and every writer has
  // matched the readers it must reach, by name (a recorder's or an echo's
  // reader would make up a matched count: the CI run of stop 41 began while
  // the recorder, not yet the leader, had matched the clock, and the leader
  // missed tick 0 and never published x0(0)).
  void wait_for_peers() {
    std::vector<std::string> clock_names{process_names::kLeader};
    if (has_attacker()) clock_names.push_back(process_names::kAttacker);
    auto missing = [this, clock_names]() {
      std::vector<std::string> m;
      const auto add = [&m](std::vector<std::string> more) { m.insert(m.end(), more.begin(), more.end()); };
      for (int i = 0; i < N_; ++i) {
        const auto& state = *states_[static_cast<std::size_t>(i)];
        add(readers_not_matched(state, seen_, {process_names::agent(i + 1)}));
        const auto& command = commands_[static_cast<std::size_t>(i)].reader();
        if (command.matched() < 1) m.push_back(process_names::agent(i + 1) + " (writer of " + command.topic() + ")");
        if (reads_attacks() && attacks_[static_cast<std::size_t>(i)].reader().matched() < 1)
          m.push_back(std::string(process_names::kAttacker) + " (writer of " + attacks_[static_cast<std::size_t>(i)].reader().topic() + ")");
      }
      if (leader_->reader().matched() < 1) m.push_back(std::string(process_names::kLeader) + " (writer of " + topics::leader_state() + ")");
      add(readers_not_matched(*clock_, seen_, clock_names, clock_readers_, "observer(s) of --clock-readers"));
      return m;
    };
    await_peers(waiter_, o_.startup_timeout_s, "", missing);
  }

  void publish_clock(long k, msg::ClockAction action) {
    msg::Clock c;
    c.stamp(stamp(o_.run_id, k, static_cast<double>(k) * s_.time.dt));
    c.action(action);
    c.steps(s_.time.steps());
    clock_->write(c);
  }

  void publish_states(long k, double t) {
    msg::State m;
    for (int i = 0; i < N_; ++i) {
      m.stamp(stamp(o_.run_id, k, t));
      m.follower(static_cast<uint16_t>(i + 1));
      m.x(to_std(world_.state(i)));
      states_[static_cast<std::size_t>(i)]->write(m);
    }
  }

  // cmds[i]: the agent's last accepted command (for chi, weights, ...), applied[i]: what the plant applies.
  StepRecord record(long k, double t, const std::vector<const msg::Command*>& cmds, const std::vector<Vec>& applied,
                    const std::vector<const msg::Attack*>& attacks, const msg::LeaderState* leader) {
    StepRecord rec;
    rec.k = k;
    rec.t = t;
    rec.leader = leader ? to_vec(leader->x()) : Vec::Constant(s_.n, std::nan(""));
    rec.followers.resize(static_cast<std::size_t>(N_));
    for (int i = 0; i < N_; ++i) {
      auto& f = rec.followers[static_cast<std::size_t>(i)];
      f.x = world_.state(i);
      f.disturbance = world_.disturbance(i, t);
      fill_from_command(f, cmds[static_cast<std::size_t>(i)], applied[static_cast<std::size_t>(i)],
                        attacks[static_cast<std::size_t>(i)], s_);
    }
    return rec;
  }

  void advance(const StepRecord& rec) {
    std::vector<Vec> applied;
    for (const auto& f : rec.followers) applied.push_back(f.command + f.attack);
    world_.step(applied);
  }

  bool run_lockstep(TelemetryWriter& telemetry, RunStatistics& stats) {
    const long steps = s_.time.steps();
    for (long k = 0; k <= steps; ++k) {
      if (stop_requested()) return false;
      const double t = world_.time();
      publish_clock(k, msg::CLOCK_STEP);
      publish_states(k, t);
      // Step k completes when every agent's cmd(k), x0(k) and u_a(k) are here
      // (or their writer is gone); lost samples are recovered by sending
      // clock(k) and state(k) again (step_protocol.hpp).
      if (!lockstep_.await(k, t, awaited_, returning_at(k), [&] { publish_clock(k, msg::CLOCK_STEP), publish_states(k, t); }))
        return false;
      StepRecord rec = decide(k, t);
      if (finish_step(k, rec, telemetry, stats)) break;
    }
    return true;
  }

  // Records step k and integrates to k+1; true at the run's last step.
  bool finish_step(long k, StepRecord& rec, TelemetryWriter& telemetry, RunStatistics& stats) {
    stats.add(rec);
    telemetry.write(rec);
    steps_done_ = k;
    progress(k);
    if (k == s_.time.steps()) return true;
    advance(rec);
    return false;
  }

  // Step k's inputs: every link resolved, the silent-agent fallback applied.
  StepRecord decide(long k, double t) {
    // The leader lost: the telemetry holds its last x0 (and so do the pinned agents); reported.
    const bool leader_fresh = leader_->resolve(k);
    const long leader_losses = leader_->reader().liveliness_losses();
    leader_silence_.note(0, k, !leader_fresh && (!realtime_ || !leader_->reader().alive()),
                         !leader_->reader().alive() || leader_losses != leader_losses_);
    leader_losses_ = leader_losses;
    std::vector<const msg::Command*> cmds;
    std::vector<Vec> applied;
    for (int i = 0; i < N_; ++i) {
      auto& c = commands_[static_cast<std::size_t>(i)];
      const bool fresh = c.resolve(k);
      cmds.push_back(c.latest() ? &*c.latest() : nullptr);
      // Real time: a command a period late is not silence; it is held up to
      // bus.hold_limit, after which the scenario's fallback applies.
      BusSpec bus = s_.bus;
      if (realtime_) bus.silent_agent = BusSpec::SilentAgent::HoldLast;
      bool silent = !fresh;
      if (fresh) {
        applied.push_back(to_vec(c.latest()->u()));
      } else {
        const Vec last = c.latest() ? to_vec(c.latest()->u()) : Vec();
        applied.push_back(plant::silent_agent_command(bus, s_.m, c.latest() ? &last : nullptr, c.latest_step(), k, s_.time.dt));
        if (realtime_) silent = !c.latest() || static_cast<double>(k - c.latest_step()) * s_.time.dt > s_.bus.hold_limit;
      }
      const long losses = c.reader().liveliness_losses();
      silent_.note(i, k, silent, !c.reader().alive() || losses != losses_[static_cast<std::size_t>(i)]);
      losses_[static_cast<std::size_t>(i)] = losses;
    }
    std::vector<const msg::Attack*> atk(static_cast<std::size_t>(N_), nullptr);
    for (std::size_t i = 0; i < attacks_.size(); ++i)
      if (attacks_[i].resolve(k)) atk[i] = &*attacks_[i].latest();
    return record(k, t, cmds, applied, atk, leader_->latest() ? &*leader_->latest() : nullptr);
  }

  bool run_realtime(TelemetryWriter& telemetry, RunStatistics& stats) {
    const long steps = s_.time.steps();
    // Tick 0 a period before state(0). The leader answers tick k with x0(k+1),
    // a period before the step that needs it, but tick 0 also with x0(0), which
    // had no period of its own: sent with state(0), it reached the plant after
    // step 0's period under CI load (twentieth session). Now x0(0) and the
    // attacker's step-0 samples have that period too.
    publish_clock(0, msg::CLOCK_STEP);
    waiter_.sleep_until(waiter_.after(s_.time.dt));
    PeriodClock period(waiter_, s_.time.dt);
    // When state(k) left (system clock, as the readers' reception times), for
    // the recent steps a command can still answer.
    constexpr long kRing = 4096;
    std::vector<long long> sent_unix_ns(kRing);
    std::vector<long> timed(commands_.size(), -1);  // per agent: the newest step whose command was timed
    for (long k = 0; k <= steps; ++k) {
      if (stop_requested()) return false;
      const double t = world_.time();
      sent_unix_ns[static_cast<std::size_t>(k % kRing)] = unix_now_ns();
      if (k > 0) publish_clock(k, msg::CLOCK_STEP);  // tick 0 went out a period ago
      publish_states(k, t);
      // The period is slept through, not woken at each arrival: woken, this
      // thread (one priority above the agents under --realtime-priority) took
      // the core from an agent at every delivery of the step it was
      // computing. What came is taken at the end, the reader holding up to
      // kLatestReaderSamples per topic. Every command's first arrival is
      // timed at its delivery into the reader (DDS reception time), a late
      // one too (of a step already applied): p99 is of all the commands, not
      // only of those in time.
      waiter_.sleep_until(period.deadline());
      for (std::size_t i = 0; i < commands_.size(); ++i)
        commands_[i].drain([&](const msg::Command& c, long long received_unix_ns) {
          const long j = c.stamp().step();
          long& last = timed[i];
          if (j <= last || j > k || k - j >= kRing) return;
          last = j;
          if (received_unix_ns <= 0) received_unix_ns = unix_now_ns();  // a transport that gave no reception time
          latency_ms_.add(static_cast<double>(received_unix_ns - sent_unix_ns[static_cast<std::size_t>(j % kRing)]) * 1e-6);
        });
      for (auto& a : attacks_) a.drain();
      leader_->drain();
      StepRecord rec = decide(k, t);
      for (auto& c : commands_) {
        if (c.latest()) {
          const long age = k - c.latest_step();
          age_steps_.add(static_cast<double>(age));
          if (age > 0) ++stale_commands_;
        } else {
          ++missing_commands_;
        }
      }
      if (finish_step(k, rec, telemetry, stats)) break;
      period.next();
    }
    overruns_ = period.overruns();
    return true;
  }

  // A line every 5 s of wall time, which kairos-launch repeats on its terminal.
  void progress(long k) {
    const auto now = Clock::now();
    if (now - last_progress_ < std::chrono::seconds(5)) return;
    last_progress_ = now;
    const double since = std::chrono::duration<double>(now - loop_start_).count();
    spdlog::info("progress: step {} of {} (t = {:.2f} s of {:g} s), {:.0f} steps/s{}", k, s_.time.steps(),
                 static_cast<double>(k) * s_.time.dt, s_.time.horizon, since > 0 ? static_cast<double>(k) / since : 0.0,
                 realtime_ ? ", " + std::to_string(stale_commands_) + " stale command-steps so far" : std::string());
  }

  nlohmann::json realtime_figures() const {
    nlohmann::json j;
    j["rate_hz"] = 1.0 / s_.time.dt;
    j["command_latency_ms"] = {{"p50", latency_ms_.quantile(0.5)},
                               {"p99", latency_ms_.quantile(0.99)},
                               {"max", latency_ms_.max()},
                               {"samples", latency_ms_.count()},
                               {"resolution", 0.01}};
    j["command_age_steps"] = {{"p50", age_steps_.quantile(0.5)}, {"p99", age_steps_.quantile(0.99)}, {"max", age_steps_.max()}};
    j["stale_command_steps"] = stale_commands_;    // follower-steps that applied an older command
    j["missing_command_steps"] = missing_commands_;  // follower-steps with no command yet (zero applied)
    j["overrun_steps"] = overruns_;                // periods the plant itself missed
    j["hold_limit_s"] = s_.bus.hold_limit;         // a command older than this falls to the silent-agent fallback
    j["realtime_priority"] = o_.realtime_priority;  // SCHED_FIFO priority of the processes (0: normal)
    return j;
  }

  std::vector<nlohmann::json> collect_reports() {
    std::vector<nlohmann::json> out(static_cast<std::size_t>(N_));
    std::vector<bool> have(static_cast<std::size_t>(N_), false);
    auto all = [&] {
      msg::Report r;
      for (int i = 0; i < N_; ++i)
        while (!have[static_cast<std::size_t>(i)] && reports_[static_cast<std::size_t>(i)]->take(r)) {
          if (r.stamp().run_id() != o_.run_id || r.follower() != i + 1) continue;
          try {
            out[static_cast<std::size_t>(i)] = nlohmann::json::parse(r.json().to_string());
            have[static_cast<std::size_t>(i)] = true;
          } catch (const std::exception& e) {
            spdlog::warn("report of agent {} is not JSON: {}", i + 1, e.what());
          }
        }
      return std::all_of(have.begin(), have.end(), [](bool b) { return b; });
    };
    if (!participant_.wait_until(all, after(o_.step_timeout_s), &stop_requested()))
      for (int i = 0; i < N_; ++i)
        if (!have[static_cast<std::size_t>(i)]) spdlog::warn("no end-of-run report from kairos-agent {}", i + 1);
    std::vector<nlohmann::json> got;
    for (int i = 0; i < N_; ++i)
      if (have[static_cast<std::size_t>(i)]) got.push_back(out[static_cast<std::size_t>(i)]);
    return got;
  }

  const ProcessOptions& o_;
  const Scenario& s_;
  int N_;
  int clock_readers_;
  bool realtime_;
  DiscoveryObserver seen_;  ///< names the participants whose readers the writers matched (wait_for_peers)
  Participant participant_;
  ParticipantWaiter waiter_{participant_};
  LockstepClock lockstep_;
  std::vector<Awaited> awaited_;  ///< what step k waits for: every cmd, every attack, x0
  plant::Plant world_;
  std::unique_ptr<Writer<msg::Clock>> clock_;
  std::vector<std::unique_ptr<Writer<msg::State>>> states_;
  std::vector<Inbox<msg::Command>> commands_;
  std::vector<Inbox<msg::Attack>> attacks_;
  std::unique_ptr<Inbox<msg::LeaderState>> leader_;
  std::vector<std::unique_ptr<Reader<msg::Report>>> reports_;
  long steps_done_ = 0;
  Clock::time_point loop_start_, last_progress_;
  double startup_s_ = 0, first_step_unix_s_ = 0;
  StreamingHistogram latency_ms_{0.01, 200.0};  // ms
  StreamingHistogram age_steps_{1.0, 1000.0};   // steps
  long stale_commands_ = 0, missing_commands_ = 0, overruns_ = 0;
  plant::SilenceLog silent_{N_};
  plant::SilenceLog leader_silence_{1};
  long leader_losses_ = 0;
  std::vector<long> losses_ = std::vector<long>(static_cast<std::size_t>(N_), 0);
};

}  // namespace

int run_plant(const ProcessOptions& o, const Scenario& s, int clock_readers) {
  PlantProcess p(o, s, clock_readers);
  return p.run();
}

}  // namespace kairos::dds
