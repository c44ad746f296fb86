// The kairos-agent process: one follower's controller on the bus.
//
// Readers: exactly its own state (kairos/plant/state/I), the status of each
// neighbour j with a_Ij > 0 (kairos/agent/j/status) and, when b_I0 > 0, the
// leader (kairos/leader/state): the topology of the graph is the set of
// subscriptions. Writers: its status, its command, its end-of-run report.
//
// Step k: on its own state(k) it publishes status(k) at once (no neighbour
// data needed, so nothing waits in a circle), waits for status(k) of every
// neighbour and x0(k) if pinned, runs FollowerController::step and publishes
// cmd(k). In real-time mode it waits for neighbours at most half a step and
// uses their latest status otherwise.
//
// Every input goes through its link (kairos/dds/link.hpp): checked, faulted
// as the scenario says, and held when nothing new and valid arrived. A
// neighbour or leader whose writer lost liveliness is not waited for; the
// agent holds its last value. It writes a checkpoint of its learned state
// (kairos/agent/follower.hpp) atomically to <run-dir>/checkpoints/ whenever a
// sample is stored and every bus.checkpoint_period; with --resume it starts
// from that checkpoint at the plant's current step.
#include <spdlog/spdlog.h>

#include <filesystem>
#include <fstream>
#include <optional>
#include <thread>

#include "agent_process.hpp"

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/agent/command_message.hpp"
#include "kairos/agent/follower.hpp"
#include "kairos/agent/policy.hpp"
#include "kairos/agent/report.hpp"
#include "kairos/background_file.hpp"
#include "kairos/dds/discovery.hpp"
#include "kairos/dds/inbox.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/deadline.hpp"
#include "kairos/files.hpp"
#include "kairos/process_names.hpp"

namespace fs = std::filesystem;
namespace msg = kairos::msg;
namespace kairos::dds {

namespace {

// The agent's participant, whose discovery `seen` names the readers its
// writers match; `stalled` (testing, AgentRun::stall_participants): in a
// partition of its own, where no peer ever matches it.
ParticipantOptions agent_participant(const ProcessOptions& o, int id, bool stalled, DiscoveryObserver& seen) {
  auto p = participant_options(o, process_names::agent(id), security::agent_identity(id));
  p.discovery_listener = &seen;
  if (stalled) p.partition += ".stalled";
  return p;
}

class AgentProcess {
 public:
  /// `started`: when the process's first participant was created; `renewals`: participants before this one.
  AgentProcess(const ProcessOptions& o, const Scenario& s, const AgentRun& agent, Clock::time_point started, int renewals)
      : o_(o), s_(s), id_(agent.id), index_(agent.id - 1), drop_command_at_(agent.drop_command_at),
        delay_command_(std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double, std::milli>(agent.delay_command_ms))),
        resume_(agent.resume),
        started_(started), renewals_(renewals), realtime_(o.mode == "realtime"),
        seen_(topics::run_partition(o.run_id)), participant_(agent_participant(o, agent.id, renewals < agent.stall_participants, seen_)),
        controller_(s, index_, design_deadline(s)),
        checkpoint_path_((fs::path(o.run_dir) / "checkpoints" / ("agent-" + std::to_string(agent.id) + ".json")).string()),
        checkpoint_period_steps_(std::max(1L, std::lround(s.bus.checkpoint_period / s.time.dt))) {
    const int id = agent.id;
    const auto kind = realtime_ ? TopicKind::Latest : TopicKind::Stream;
    const auto run = o.run_id;
    const double dt = s.time.dt;
    state_ = std::make_unique<Inbox<msg::State>>(
        participant_.reader<msg::State, msg::StatePubSubType>(topics::plant_state(id), kind),
        LinkReceiver<msg::State>(topics::plant_state(id), LinkModel(s.faults, BusTopic::State, id, id, dt),
                                 [this, run](const msg::State& m) { return check_state(m, s_, run, id_); }, s));
    for (int j : s.graph.neighbours(index_))
      neighbours_.emplace_back(
          participant_.reader<msg::Status, msg::StatusPubSubType>(topics::agent_status(j + 1), kind),
          LinkReceiver<msg::Status>(topics::agent_status(j + 1), LinkModel(s.faults, BusTopic::Status, j + 1, id, dt),
                                    [this, run, j](const msg::Status& m) { return check_status(m, s_, run, j + 1); }, s));
    if (s.graph.b(index_) > 0)
      leader_ = std::make_unique<Inbox<msg::LeaderState>>(
          participant_.reader<msg::LeaderState, msg::LeaderStatePubSubType>(topics::leader_state(), kind),
          LinkReceiver<msg::LeaderState>(topics::leader_state(), LinkModel(s.faults, BusTopic::Leader, 0, id, dt),
                                         [this, run](const msg::LeaderState& m) { return check_leader(m, s_, run); }, s));
    if (realtime_) {  // an input after its step is used at the next one (LinkReceiver::accept_late)
      state_->accept_late();
      for (auto& n : neighbours_) n.accept_late();
      if (leader_) leader_->accept_late();
    }
    status_ = participant_.writer<msg::Status, msg::StatusPubSubType>(topics::agent_status(id), kind);
    for (int i = 0; i < s.followers_count(); ++i)
      if (s.graph.a(i, index_) > 0) listeners_.push_back(process_names::agent(i + 1));
    std::vector<PeerInput> inputs;
    for (auto& n : neighbours_) inputs.push_back({&n, n.reader().topic()});
    if (leader_) inputs.push_back({leader_.get(), topics::leader_state()});
    protocol_.emplace(waiter_, step_timeouts(o), realtime_, dt, "agent " + std::to_string(id), *state_, std::move(inputs));
    fs::create_directories(fs::path(checkpoint_path_).parent_path());
  }

  int run() {
    const auto t0 = Clock::now();
    wire_up();
    spdlog::info("follower {}: {} neighbour(s){}, {} listener(s); all peers matched after {:.3f} s", id_, neighbours_.size(),
                 leader_ ? ", pinned to the leader" : "", listeners_.size(), std::chrono::duration<double>(Clock::now() - t0).count());
    const long steps = s_.time.steps();
    long k = resume_ ? resume() : 0;
    for (; k <= steps; ++k) {
      if (stop_requested()) return kExitInterrupted;
      if (!step(k)) return kExitInterrupted;  // in real time, k may jump to the newest state
    }
    write_checkpoint(steps);
    flush_checkpoint();
    publish_report();
    long refused = state_->counters().total_rejected();
    for (const auto& n : neighbours_) refused += n.counters().total_rejected();
    if (leader_) refused += leader_->counters().total_rejected();
    spdlog::info("finished at step {}: {} hand-over(s) accepted, {} sample(s) refused, {} step(s) skipped, {} checkpoint(s) taken, {} written "
                 "(at most one per {} ms)",
                 steps, controller_.handovers().accepted, refused, protocol_->steps_skipped(), checkpoint_file_.submitted(), checkpoint_file_.written(),
                 kCheckpointSpacing.count());
    return kExitOk;
  }

 private:
  // Every reader matched and the status reaches every listening neighbour;
  // only then the command writer appears, so the plant's startup barrier
  // (matched commands) means every agent is fully wired. It is the last thing
  // created: the plant begins the run as soon as it matches, and state(0)
  // then comes within a millisecond.
  void wire_up() {
    report_ = participant_.writer<msg::Report, msg::ReportPubSubType>(topics::agent_report(id_), TopicKind::Report);
    auto missing = [this] {
      std::vector<std::string> m;
      if (state_->reader().matched() < 1) m.push_back("kairos-plant (writer of " + state_->reader().topic() + ")");
      for (auto& n : neighbours_)
        if (n.reader().matched() < 1) m.push_back("a neighbour (writer of " + n.reader().topic() + ")");
      if (leader_ && leader_->reader().matched() < 1) m.push_back("kairos-leader (writer of " + topics::leader_state() + ")");
      for (auto& name : readers_not_matched(*status_, seen_, listeners_))
        m.push_back(std::move(name));
      return m;
    };
    // A secure startup renews the participant while peers are missing (step_protocol.hpp, startup_wait).
    await_peers_renewing(waiter_, std::chrono::duration<double>(Clock::now() - started_).count(), o_.startup_timeout_s,
                         renew_participant_after(o_), renewals_, renewal_stagger_s(2 + id_), "agent " + std::to_string(id_), missing);
    command_ = participant_.writer<msg::Command, msg::CommandPubSubType>(topics::agent_command(id_),
                                                                          realtime_ ? TopicKind::Latest : TopicKind::Stream);
  }

  // --resume: the plant's current step, and the learned state of the checkpoint.
  long resume() {
    if (!participant_.wait_until([&] { return (state_->drain(), state_->newest_offered() >= 0); }, after(o_.startup_timeout_s),
                                 &stop_requested()))
      throw PeerTimeout("agent " + std::to_string(id_) + " resuming: no state from kairos-plant within " +
                        std::to_string(o_.startup_timeout_s) + " s");
    // The plant's history (the last 64 states) arrives at once; join at its newest step.
    // (Lockstep: the plant waits at a scheduled restart, so the newest stops
    // changing; real time: it never stops, take the newest after 0.1 s.)
    long k = -1;
    const auto settle = after(2.0);
    for (int quiet = 0; quiet < 3 && !stop_requested() && Clock::now() < settle; ++quiet) {
      participant_.wait_until([] { return false; }, after(0.1), &stop_requested());
      state_->drain();
      if (state_->newest_offered() != k) quiet = 0;
      k = state_->newest_offered();
      if (realtime_) break;
    }
    // The history before step k is not news: skip it rather than count it refused.
    state_->skip_to(k);
    for (auto& n : neighbours_) n.skip_to(k);
    if (leader_) leader_->skip_to(k);
    resumed_["at_step"] = k;
    std::ifstream in(checkpoint_path_);
    if (!in) {
      spdlog::warn("--resume: no checkpoint at {}; starting with the scenario's initial critic at step {}", checkpoint_path_, k);
      resumed_["checkpoint"] = nullptr;
      return k;
    }
    const auto j = nlohmann::json::parse(in, nullptr, false);
    if (j.is_discarded()) throw std::runtime_error("--resume: " + checkpoint_path_ + " is not valid JSON (refusing to use it)");
    const long from = j.value("step", -1L);
    try {
      controller_.restore(j, k == from + 1);
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error("--resume: " + checkpoint_path_ + ": " + e.what());
    }
    const long carried = carry_bus_counters(j);
    last_events_ = controller_.learned_events();
    last_checkpoint_step_ = from;
    resumed_["checkpoint"] = checkpoint_path_;
    resumed_["checkpoint_step"] = from;
    resumed_["replay_samples"] = controller_.replay_stack().size();
    resumed_["off_policy_windows"] = j.at("off_policy_windows").size();
    resumed_["contiguous"] = k == from + 1;
    auto restored = controller_.checkpoint(from);
    if (j.contains("bus")) restored["bus"] = j["bus"];
    write_atomically((fs::path(checkpoint_path_).parent_path() / ("agent-" + std::to_string(id_) + ".restored.json")).string(),
                     restored.dump() + "\n");
    spdlog::info("resumed from the checkpoint of step {} at step {}: {} replay samples, {} off-policy windows, {} refusal(s) carried", from,
                 k, controller_.replay_stack().size(), j.at("off_policy_windows").size(), carried);
    return k;
  }

  // The learned state and this incarnation's link counters: a restarted
  // agent carries them on, so refusals before a crash stay in the run's account
  // (up to the last checkpoint; what came between it and the kill is lost).
  // The file is written on checkpoint_file_'s thread (background_file.hpp):
  // the step goes on while the file system works.
  void write_checkpoint(long k) {
    auto j = controller_.checkpoint(k);
    j["bus"] = {{"links", links_json()}, {"steps_without_input", steps_without_input_}};
    checkpoint_file_.submit(j.dump() + "\n");
    last_checkpoint_step_ = k;
  }

  // The last checkpoint on disk before the report says which step it holds.
  void flush_checkpoint() {
    constexpr auto kFlushTimeout = std::chrono::seconds(30);
    if (!checkpoint_file_.flush(kFlushTimeout))
      throw std::runtime_error("agent " + std::to_string(id_) + ": the checkpoint " + checkpoint_path_ + " was not written within " +
                               std::to_string(kFlushTimeout.count()) + " s");
  }

  // Due on a stored sample (a learned event) and every checkpoint period;
  // made when the file can take it (at most every kCheckpointSpacing), so a
  // burst of stored samples is one checkpoint of the newest state.
  void maybe_checkpoint(long k) {
    const long events = controller_.learned_events();
    if (events != last_events_ || k - last_checkpoint_step_ >= checkpoint_period_steps_) {
      last_events_ = events;
      checkpoint_due_ = true;
    }
    if (checkpoint_due_ && checkpoint_file_.ready()) {
      write_checkpoint(k);
      checkpoint_due_ = false;
    }
  }

  // Step k (step_protocol.hpp): state(k) -> status(k) -> the neighbours'
  // status(k) and x0(k) -> the controller -> cmd(k).
  bool step(long& k) {
    const bool first = k == 0 || resume_;
    const auto resend_last = [&] {
      if (last_status_ && last_command_) status_->write(*last_status_), command_->write(*last_command_);
    };
    switch (protocol_->await_state(k, first, resend_last)) {
      case PeerStep::StateWait::Interrupted: return false;
      case PeerStep::StateWait::Rejoined: controller_.discontinuity(); break;
      case PeerStep::StateWait::Here: break;
    }
    resume_ = false;
    state_->resolve(k);
    if (!state_->latest()) throw std::runtime_error("agent " + std::to_string(id_) + ": no valid state at step " + std::to_string(k));
    const double t = static_cast<double>(k) * s_.time.dt;  // the step's time, also when the state is held
    const SmallVec x = to_small(state_->latest()->x());
    if (!last_status_) last_status_.emplace();
    to_message(controller_.status(x), o_.run_id, k, t, *last_status_);  // in place: its vectors are reused
    status_->write(*last_status_);
    switch (protocol_->await_inputs(k, first, [&] { status_->write(*last_status_); })) {
      case PeerStep::InputWait::Interrupted: return false;
      case PeerStep::InputWait::PlantAhead: return true;  // the next step joins the plant where it is
      case PeerStep::InputWait::Complete:
      case PeerStep::InputWait::Partial: break;
    }
    control(k, t, x);
    return true;
  }

  // The topics of the inputs with no valid sample yet (after resolve), for the warning.
  std::string inputs_never_heard() const {
    std::string out;
    auto add = [&](const std::string& topic) { out += (out.empty() ? "" : ", ") + topic; };
    for (const auto& n : neighbours_)
      if (!n.latest()) add(n.reader().topic());
    if (leader_ && !leader_->latest()) add(topics::leader_state());
    return out;
  }

  // The controller's step on what the links resolved for step k, and cmd(k).
  void control(long k, double t, const SmallVec& x) {
    nbs_.clear();
    bool missing = false;
    for (auto& n : neighbours_) {
      n.resolve(k);
      if (!n.latest()) missing = true;
      else nbs_.push_back(from_message(*n.latest()));
    }
    SmallVec x0 = SmallVec::Zero(s_.n);
    if (leader_) {
      leader_->resolve(k);
      if (!leader_->latest()) missing = true;
      else x0 = to_small(leader_->latest()->x());
    }
    if (missing) {
      // An input never heard from (its writer died before it spoke): no chi
      // can be formed. Real time: send nothing (the plant's fallback applies);
      // lockstep: the zero command, so that the run goes on.
      ++steps_without_input_;
      if (steps_without_input_ <= 3) spdlog::warn("step {}: no valid sample yet on {}; no control", k, inputs_never_heard());
      if (!realtime_) {
        last_command_ = command_message(Vec::Zero(s_.m), id_, o_.run_id, k, t);
        command_->write(*last_command_);
      }
      return;
    }
    const auto& out = controller_.step(k, t, x, nbs_, x0);

    if (!last_command_) last_command_.emplace();
    agent::command_message(out, s_, id_, o_.run_id, k, t, *last_command_);  // in place: its vectors are reused
    if (k == drop_command_at_) {
      spdlog::warn("test: not sending cmd({}) the first time", k);
      drop_command_at_ = -1;
    } else {
      if (delay_command_ > Clock::duration::zero()) std::this_thread::sleep_for(delay_command_);
      command_->write(*last_command_);
    }
    maybe_checkpoint(k);
  }

  nlohmann::json links_json() const {
    nlohmann::json links = nlohmann::json::array();
    auto add = [&](const std::string& topic, const LinkCounters& c) { links.push_back(link_json(topic, c)); };
    add(state_->reader().topic(), state_->counters());
    for (const auto& n : neighbours_) add(n.reader().topic(), n.counters());
    if (leader_) add(leader_->reader().topic(), leader_->counters());
    return links;
  }

  // A checkpoint's "bus": its links' counters are added to this incarnation's,
  // matched by topic. A checkpoint without it (older) carries nothing; a link
  // of another topic or a malformed count is refused like any bad checkpoint.
  long carry_bus_counters(const nlohmann::json& j) {
    if (!j.contains("bus")) return 0;
    long refusals = 0;
    try {
      const auto& bus = j.at("bus");
      for (const auto& l : bus.at("links")) {
        const auto topic = l.at("topic").get<std::string>();
        const LinkCounters c = link_counters(l);
        bool found = false;
        auto carry = [&](auto& inbox) {
          if (inbox.reader().topic() != topic) return;
          inbox.carry_counters(c);
          found = true;
        };
        carry(*state_);
        for (auto& n : neighbours_) carry(n);
        if (leader_) carry(*leader_);
        if (!found) throw std::invalid_argument("a link on " + topic + ", which this agent does not read");
        refusals += c.total_rejected();
      }
      steps_without_input_ += bus.at("steps_without_input").get<long>();
    } catch (const std::exception& e) {  // a malformed or foreign "bus" (json::exception, invalid_argument)
      throw std::runtime_error("--resume: " + checkpoint_path_ + ": bus: " + e.what());
    }
    return refusals;
  }

  nlohmann::json bus_report() {
    return {{"links", links_json()}, {"steps_without_input", steps_without_input_}, {"steps_skipped", protocol_->steps_skipped()},
            {"checkpoints_taken", checkpoint_file_.submitted()}, {"checkpoints_written", checkpoint_file_.written()}, {"participant_renewals", renewals_},
            {"checkpoint_last_step", last_checkpoint_step_}, {"resumed", resumed_.empty() ? nlohmann::json(nullptr) : resumed_}};
  }

  void publish_report() {
    auto report = agent::agent_report(s_, controller_);
    report["bus"] = bus_report();
    const std::string text = report.dump();
    auto r = std::make_unique<msg::Report>();
    r->stamp(stamp(o_.run_id, s_.time.steps(), s_.time.horizon));
    r->follower(static_cast<uint16_t>(id_));
    if (text.size() >= 32768) spdlog::warn("report truncated to 32 KiB");
    r->json(text.substr(0, 32767));
    report_->write(*r);
    // Every writer, not just the report's: the last commands and statuses may
    // still be owed to a reader that lags (kairos-record), and leaving drops them.
    acknowledge_before_leaving(participant_, "the end-of-run report, the last commands or statuses were");
  }

  const ProcessOptions& o_;
  const Scenario& s_;
  int id_, index_;
  long drop_command_at_;
  Clock::duration delay_command_;  ///< testing: --test-delay-command
  bool resume_;
  Clock::time_point started_;
  int renewals_;
  bool realtime_;
  DiscoveryObserver seen_;  ///< names the participants whose readers the writers matched (wire_up)
  Participant participant_;
  ParticipantWaiter waiter_{participant_};
  agent::FollowerController controller_;
  std::unique_ptr<Inbox<msg::State>> state_;
  std::vector<Inbox<msg::Status>> neighbours_;
  std::unique_ptr<Inbox<msg::LeaderState>> leader_;
  std::unique_ptr<Writer<msg::Status>> status_;
  std::unique_ptr<Writer<msg::Command>> command_;
  std::unique_ptr<Writer<msg::Report>> report_;
  std::optional<PeerStep> protocol_;
  std::vector<std::string> listeners_;  ///< the neighbours that read this agent's status (a_ji > 0)
  std::optional<msg::Status> last_status_;
  std::optional<msg::Command> last_command_;
  std::vector<NeighbourStatus> nbs_;  ///< the neighbours' statuses of this step (a reused buffer)
  std::string checkpoint_path_;
  // Wall time between checkpoints: ring16's lockstep ran 1.13-1.28x as fast with 0.5 s as with 0.1 s (docs/benchmarks.md).
  static constexpr std::chrono::milliseconds kCheckpointSpacing{500};
  BackgroundFile checkpoint_file_{checkpoint_path_, kCheckpointSpacing};  ///< after checkpoint_path_, which it is made from
  long checkpoint_period_steps_;
  long last_checkpoint_step_ = -1, last_events_ = -1, steps_without_input_ = 0;
  bool checkpoint_due_ = false;  ///< learned since the last checkpoint, or its period passed
  nlohmann::json resumed_ = nlohmann::json::object();
};

}  // namespace

int run_agent(const ProcessOptions& o, const Scenario& s, const AgentRun& run) {
  return run_renewing_participant("agent " + std::to_string(run.id), [&](Clock::time_point started, int renewals) {
    AgentProcess a(o, s, run, started, renewals);
    return a.run();
  });
}

}  // namespace kairos::dds
