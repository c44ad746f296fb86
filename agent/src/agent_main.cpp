// kairos-agent --id I: one follower's controller on the bus.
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
#include <spdlog/spdlog.h>

#include <optional>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/agent/deadline.hpp"
#include "kairos/agent/follower.hpp"
#include "kairos/agent/policy.hpp"
#include "kairos/dds/inbox.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/sim/summary.hpp"

namespace msg = kairos::msg;
using namespace kairos;
using namespace kairos::dds;

namespace {

class AgentProcess {
 public:
  AgentProcess(const ProcessOptions& o, const Scenario& s, int id, long drop_command_at)
      : o_(o), s_(s), id_(id), index_(id - 1), drop_command_at_(drop_command_at), realtime_(o.mode == "realtime"),
        participant_(participant_options(o, "kairos-agent-" + std::to_string(id))),
        controller_(s, index_, agent::design_deadline(s)) {
    const auto kind = realtime_ ? TopicKind::Latest : TopicKind::Stream;
    const auto run = o.run_id;
    state_ = std::make_unique<Inbox<msg::State>>(
        participant_.reader<msg::State, msg::StatePubSubType>(topics::plant_state(id), kind),
        [this, run](const msg::State& m, long k) { return check_state(m, s_, run, k, id_); });
    for (int j : s.graph.neighbours(index_))
      neighbours_.emplace_back(
          participant_.reader<msg::Status, msg::StatusPubSubType>(topics::agent_status(j + 1), kind),
          [this, run, j](const msg::Status& m, long k) { return check_status(m, s_, run, k, j + 1); });
    if (s.graph.b(index_) > 0)
      leader_ = std::make_unique<Inbox<msg::LeaderState>>(
          participant_.reader<msg::LeaderState, msg::LeaderStatePubSubType>(topics::leader_state(), kind),
          [this, run](const msg::LeaderState& m, long k) { return check_leader(m, s_, run, k); });
    status_ = participant_.writer<msg::Status, msg::StatusPubSubType>(topics::agent_status(id), kind);
    for (int i = 0; i < s.followers_count(); ++i)
      if (s.graph.a(i, index_) > 0) ++listeners_;
  }

  int run() {
    wire_up();
    const long steps = s_.time.steps();
    for (long k = 0; k <= steps; ++k) {
      if (stop_requested()) return kExitInterrupted;
      if (!step(k)) return kExitInterrupted;  // in real time, k may jump to the newest state
    }
    publish_report();
    return kExitOk;
  }

 private:
  // Every reader matched and the status reaches every listening neighbour;
  // only then the command writer appears, so the plant's startup barrier
  // (matched commands) means every agent is fully wired.
  void wire_up() {
    auto missing = [this] {
      std::vector<std::string> m;
      if (state_->reader().matched() < 1) m.push_back("kairos-plant (writer of " + state_->reader().topic() + ")");
      for (auto& n : neighbours_)
        if (n.reader().matched() < 1) m.push_back("a neighbour (writer of " + n.reader().topic() + ")");
      if (leader_ && leader_->reader().matched() < 1) m.push_back("kairos-leader (writer of " + topics::leader_state() + ")");
      if (status_->matched() < listeners_)
        m.push_back(std::to_string(listeners_ - status_->matched()) + " neighbour(s) (readers of " + status_->topic() + ")");
      return m;
    };
    if (!participant_.wait_until([&] { return missing().empty(); }, after(o_.startup_timeout_s), &stop_requested())) {
      if (stop_requested()) throw PeerTimeout("interrupted while waiting for peers");
      std::string list;
      for (const auto& m : missing()) list += (list.empty() ? "" : ", ") + m;
      throw PeerTimeout("agent " + std::to_string(id_) + " startup: no answer within " +
                        std::to_string(o_.startup_timeout_s) + " s from " + list);
    }
    command_ = participant_.writer<msg::Command, msg::CommandPubSubType>(topics::agent_command(id_),
                                                                          realtime_ ? TopicKind::Latest : TopicKind::Stream);
    report_ = participant_.writer<msg::Report, msg::ReportPubSubType>(topics::agent_report(id_), TopicKind::Report);
  }

  bool step(long& k) {
    const double timeout = k == 0 ? o_.startup_timeout_s : o_.step_timeout_s;
    // Own state(k).
    // In lockstep, a repeated state(k-1) means the plant lost something of
    // step k-1: send this agent's status and command of that step again.
    auto own_state = [&] {
      const bool here = state_->poll(k);
      if (state_->take_repeat() && last_status_ && last_command_) {
        status_->write(*last_status_);
        command_->write(*last_command_);
      }
      return here;
    };
    bool got = realtime_ ? participant_.wait_until([&] { return state_->poll_latest() || state_->latest_step() >= k; },
                                                   after(timeout), &stop_requested())
                         : participant_.wait_until(own_state, after(timeout), &stop_requested());
    if (!got) {
      if (stop_requested()) return false;
      throw PeerTimeout("agent " + std::to_string(id_) + ", step " + std::to_string(k) + ": no state from kairos-plant within " +
                        std::to_string(timeout) + " s");
    }
    if (realtime_) k = state_->latest_step();  // skip to the newest state if behind
    const msg::State& st = realtime_ ? *state_->latest() : state_->get();
    const Vec x = to_vec(st.x());
    const double t = st.stamp().t();
    last_status_ = to_message(controller_.status(x), o_.run_id, k, t);
    status_->write(*last_status_);

    // Neighbours' status(k) and the leader's x0(k).
    auto complete = [&] {
      bool all = true;
      for (auto& n : neighbours_) all = (realtime_ ? (n.poll_latest(), n.latest_step() >= k) : n.poll(k)) && all;
      if (leader_) all = (realtime_ ? (leader_->poll_latest(), leader_->latest_step() >= k) : leader_->poll(k)) && all;
      return all;
    };
    const double wait = realtime_ ? 0.5 * s_.time.dt : timeout;
    bool done = participant_.wait_until(complete, after(realtime_ ? wait : 0.1), &stop_requested());
    // Lockstep: a neighbour may have lost this status; repeat it while waiting.
    for (const auto deadline = after(wait); !done && !realtime_ && Clock::now() < deadline && !stop_requested();) {
      status_->write(*last_status_);
      done = participant_.wait_until(complete, std::min(deadline, after(0.1)), &stop_requested());
    }
    if (!done) {
      if (stop_requested()) return false;
      if (!realtime_) {
        std::string who;
        for (auto& n : neighbours_)
          if (!n.has(k)) who += " " + n.reader().topic();
        if (leader_ && !leader_->has(k)) who += " " + topics::leader_state();
        throw PeerTimeout("agent " + std::to_string(id_) + ", step " + std::to_string(k) + ": nothing within " +
                          std::to_string(wait) + " s on" + who);
      }
    }
    std::vector<agent::NeighbourStatus> nbs;
    for (auto& n : neighbours_) {
      if (realtime_ && !n.latest()) return true;  // a neighbour never spoke yet: skip this step
      nbs.push_back(from_message(realtime_ ? *n.latest() : n.get()));
    }
    Vec x0 = Vec::Zero(s_.n);
    if (leader_) {
      if (realtime_ && !leader_->latest()) return true;
      x0 = to_vec(realtime_ ? leader_->latest()->x() : leader_->get().x());
    }
    const auto out = controller_.step(k, t, x, nbs, x0);

    msg::Command c;
    c.stamp(stamp(o_.run_id, k, t));
    c.follower(static_cast<uint16_t>(id_));
    c.u(to_std(out.command));
    c.saturated((out.command.cwiseAbs().array() >= s_.control.u_bar.array() * std::tanh(agent::kTanhArgumentBound)).any());
    c.chi(to_std(out.chi));
    c.weights(to_std(out.weights));
    c.residual(out.residual);
    c.sigma_min(out.sigma_min);
    c.handovers_accepted(static_cast<int32_t>(out.handovers_accepted));
    c.handovers_rejected(static_cast<int32_t>(out.handovers_rejected));
    if (k == drop_command_at_) {
      spdlog::warn("test: not sending cmd({}) the first time", k);
      drop_command_at_ = -1;
    } else {
      command_->write(c);
    }
    last_command_ = std::move(c);
    return true;
  }

  void publish_report() {
    const std::string text = sim::agent_report(s_, controller_).dump();
    auto r = std::make_unique<msg::Report>();
    r->stamp(stamp(o_.run_id, s_.time.steps(), s_.time.horizon));
    r->follower(static_cast<uint16_t>(id_));
    if (text.size() >= 32768) spdlog::warn("report truncated to 32 KiB");
    r->json(text.substr(0, 32767));
    report_->write(*r);
    if (!report_->wait_acknowledged(std::chrono::milliseconds(static_cast<long>(o_.step_timeout_s * 1000))))
      spdlog::warn("the end-of-run report was not acknowledged by the plant");
  }

  const ProcessOptions& o_;
  const Scenario& s_;
  int id_, index_;
  long drop_command_at_;
  bool realtime_;
  Participant participant_;
  agent::FollowerController controller_;
  std::unique_ptr<Inbox<msg::State>> state_;
  std::vector<Inbox<msg::Status>> neighbours_;
  std::unique_ptr<Inbox<msg::LeaderState>> leader_;
  std::unique_ptr<Writer<msg::Status>> status_;
  std::unique_ptr<Writer<msg::Command>> command_;
  std::unique_ptr<Writer<msg::Report>> report_;
  int listeners_ = 0;
  std::optional<msg::Status> last_status_;
  std::optional<msg::Command> last_command_;
};

}  // namespace

int main(int argc, char** argv) {
  ProcessOptions o;
  int id = 0;
  long drop_command_at = -1;
  return process_main(
      "kairos-agent: one follower's IRL controller on the bus. It reads its own state, its neighbours'\n"
      "status and (if pinned) the leader, and publishes its status and its bounded command.",
      argc, argv, o,
      [&](CLI::App& app) {
        app.add_option("--id", id, "follower id (1..N)")->required()->check(CLI::PositiveNumber);
        app.add_option("--test-drop-command", drop_command_at,
                       "testing: do not send the command of this step the first time (the plant must recover)");
      },
      [&] {
        spdlog::set_pattern("[%H:%M:%S.%e] [kairos-agent " + std::to_string(id) + "] [%l] %v");
        const Scenario s = load_process_scenario(o);
        if (id > s.followers_count())
          throw ScenarioError(o.scenario, "followers", "--id " + std::to_string(id) + " names no follower (the scenario has " +
                                                         std::to_string(s.followers_count()) + ")");
        AgentProcess a(o, s, id, drop_command_at);
        return a.run();
      });
}
