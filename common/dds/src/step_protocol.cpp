#include "kairos/dds/step_protocol.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>

namespace kairos::dds {

namespace {
std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", s);
  return b;
}
}  // namespace

void await_peers(StepWaiter& waiter, double timeout_s, const std::string& who,
                 const std::function<std::vector<std::string>()>& missing) {
  // Every 5 s, say who is still missing (a large or secure start can take a while).
  const auto deadline = waiter.after(timeout_s);
  const auto listed = [&](std::size_t at_most) {
    const auto m = missing();
    std::string list;
    for (std::size_t q = 0; q < m.size() && q < at_most; ++q) list.append(q ? ", " : "").append(m[q]);
    if (m.size() > at_most) list += " and " + std::to_string(m.size() - at_most) + " more";
    return std::make_pair(m.size(), list);
  };
  for (double waited = 0;;) {
    const double slice = std::min(5.0, timeout_s - waited);
    if (waiter.wait_until([&] { return missing().empty(); }, std::min(deadline, waiter.after(slice)))) return;
    if (waiter.stop_requested()) throw PeerTimeout("interrupted while waiting for peers");
    waited += slice;
    if (waited >= timeout_s || waiter.now() >= deadline) break;
    const auto [count, list] = listed(6);
    spdlog::info("{}startup: after {} s still waiting for {} peer endpoint(s): {}", who.empty() ? "" : who + " ", seconds(waited), count,
                 list);
  }
  const std::string list = listed(1000).second;
  throw PeerTimeout((who.empty() ? std::string() : who + " ") + "startup: no answer within " + seconds(timeout_s) + " s from " + list);
}

std::vector<std::string> readers_not_matched(const std::vector<std::string>& matched, const std::vector<std::string>& expected,
                                             const std::string& topic, int others, const std::string& others_are) {
  std::vector<std::string> out;
  for (const auto& name : expected)
    if (std::find(matched.begin(), matched.end(), name) == matched.end()) out.push_back(name + " (reader of " + topic + ")");
  const auto other = std::count_if(matched.begin(), matched.end(), [&](const std::string& name) {
    return std::find(expected.begin(), expected.end(), name) == expected.end();
  });
  if (other < others) out.push_back(std::to_string(others - other) + " " + others_are + " (readers of " + topic + ")");
  return out;
}

StartupWait startup_wait(double elapsed_s, double timeout_s, double renew_after_s, int renewals, double stagger_s) {
  const double left = std::max(0.0, timeout_s - elapsed_s);
  const double wait = renew_after_s + stagger_s;
  if (renew_after_s > 0 && renewals < kMaxParticipantRenewals && left - wait >= renew_after_s) return {wait, true};
  return {left, false};
}

double renewal_stagger_s(int rank) { return 0.75 * static_cast<double>(std::max(rank, 0) % 4); }

void await_peers_renewing(StepWaiter& waiter, double elapsed_s, double timeout_s, double renew_after_s, int renewals,
                          double stagger_s, const std::string& who, const std::function<std::vector<std::string>()>& missing) {
  const auto plan = startup_wait(elapsed_s, timeout_s, renew_after_s, renewals, stagger_s);
  try {
    await_peers(waiter, plan.wait_s, who, missing);
  } catch (const PeerTimeout& e) {
    if (waiter.stop_requested()) throw;
    if (plan.renew_if_missing) throw ParticipantStalled(e.what());
    if (renewals == 0) throw;
    throw PeerTimeout(std::string(e.what()) + " (after " + std::to_string(renewals) + " participant renewal(s), " +
                      seconds(timeout_s) + " s in all)");
  }
}

bool LockstepClock::await(long k, double t, const std::vector<Awaited>& inputs, const std::set<std::string>& returning,
                          const std::function<void()>& resend) {
  // A process scheduled back at this step must answer; any other is not
  // waited for once its writer is gone.
  auto answered = [&](const Awaited& a) { return returning.count(a.process) ? a.input->poll(k) : a.input->ready(k); };
  auto complete = [&] {
    bool all = true;
    for (const auto& a : inputs) all = answered(a) && all;  // every input polled, none short-circuited
    return all;
  };
  const double limit = returning.empty() ? timeouts_.step_s : timeouts_.startup_s;
  const auto deadline = waiter_.after(limit);
  bool done = false;
  while (!(done = waiter_.wait_until(complete, std::min(deadline, waiter_.after(timeouts_.repeat_s)))) &&
         waiter_.now() < deadline && !waiter_.stop_requested()) {
    ++repeats_;
    if (repeats_ <= 5) spdlog::warn("step {}: still waiting, sending clock and states again", k);
    resend();
  }
  if (done) return true;
  if (waiter_.stop_requested()) return false;
  std::string who;
  for (const auto& a : inputs)
    if (!answered(a)) who.append(who.empty() ? " " : ", ").append(a.who);
  char when[64];
  std::snprintf(when, sizeof when, "step %ld (t = %g s)", k, t);
  throw PeerTimeout(std::string(when) + ": no message within " + seconds(limit) + " s from" + who);
}

PeerStep::PeerStep(StepWaiter& waiter, StepTimeouts timeouts, bool realtime, double dt, std::string name, StepInput& own_state,
                   std::vector<PeerInput> inputs)
    : waiter_(waiter), timeouts_(timeouts), realtime_(realtime), dt_(dt), name_(std::move(name)), state_(own_state),
      inputs_(std::move(inputs)) {}

PeerStep::StateWait PeerStep::await_state(long& k, bool first, const std::function<void()>& resend_last) {
  const double limit = first ? timeouts_.startup_s : timeouts_.step_s;
  bool rejoined = false;
  auto lockstep_here = [&] {
    bool here = state_.poll(k);
    // The plant is ahead without our step: it went on without us (we were
    // cut off, e.g. a network partition). Join at its newest step.
    if (!here && state_.newest_offered() > k) {
      const long newest = state_.newest_offered();
      spdlog::warn("step {}: the plant is at step {} without us; joining there", k, newest);
      steps_skipped_ += newest - k;
      k = newest;
      state_.skip_to(k);
      for (auto& in : inputs_) in.input->skip_to(k);
      rejoined = true;
      here = state_.poll(k);
    }
    if (state_.take_repeat()) resend_last();  // the plant lost something of step k-1
    return here;
  };
  auto here = [&] { return realtime_ ? (state_.drain(), state_.newest_offered() >= k) : lockstep_here(); };
  const auto deadline = waiter_.after(limit);
  bool got = waiter_.wait_until(here, std::min(deadline, waiter_.after(timeouts_.warn_s)));
  if (!got && !waiter_.stop_requested() && waiter_.now() < deadline) {
    spdlog::warn("step {}: no state from kairos-plant for {} s; waiting up to {} s", k, timeouts_.warn_s, limit);
    got = waiter_.wait_until(here, deadline);
  }
  if (!got) {
    if (waiter_.stop_requested()) return StateWait::Interrupted;
    throw PeerTimeout(name_ + ", step " + std::to_string(k) + ": no state from kairos-plant within " + seconds(limit) + " s" +
                      (state_.writer_alive() ? "" : " (its writer lost liveliness)"));
  }
  if (realtime_) k = std::max(k, state_.newest_offered());  // behind: on to the newest state
  return rejoined ? StateWait::Rejoined : StateWait::Here;
}

bool PeerStep::plant_ahead(long k) { return !realtime_ && (state_.drain(), state_.newest_offered() > k); }

std::string PeerStep::missing(long k) {
  std::string who;
  for (auto& in : inputs_)
    if (!in.input->ready(k)) who.append(" ").append(in.topic);
  return who;
}

PeerStep::InputWait PeerStep::await_inputs(long k, bool first, const std::function<void()>& resend_status) {
  auto complete = [&] {
    if (plant_ahead(k)) return true;
    bool all = true;
    for (auto& in : inputs_) all = in.input->ready(k) && all;
    return all;
  };
  const double limit = realtime_ ? 0.5 * dt_ : first ? timeouts_.startup_s : timeouts_.step_s;
  const auto deadline = waiter_.after(limit);
  bool done = waiter_.wait_until(complete, realtime_ ? deadline : std::min(deadline, waiter_.after(timeouts_.repeat_s)));
  // Lockstep: a neighbour may have lost this status; repeat it while waiting.
  const long warn_after = std::max(1L, std::lround(timeouts_.warn_s / timeouts_.repeat_s));
  for (long repeats = 0; !done && !realtime_ && waiter_.now() < deadline && !waiter_.stop_requested();) {
    resend_status();
    done = waiter_.wait_until(complete, std::min(deadline, waiter_.after(timeouts_.repeat_s)));
    if (!done && ++repeats == warn_after) spdlog::warn("step {}: still waiting after {} s on{}", k, timeouts_.warn_s, missing(k));
  }
  if (!done) {
    if (waiter_.stop_requested()) return InputWait::Interrupted;
    if (realtime_) return InputWait::Partial;
    throw PeerTimeout(name_ + ", step " + std::to_string(k) + ": nothing within " + seconds(limit) + " s on" + missing(k));
  }
  if (plant_ahead(k)) {
    spdlog::warn("step {}: the plant went on to step {} without us; skipping this step", k, state_.newest_offered());
    return InputWait::PlantAhead;
  }
  return InputWait::Complete;
}

ClockEnd follow_clock(StepWaiter& waiter, ClockInput& clock, StepTimeouts timeouts, long steps,
                      const std::function<void(long, double)>& on_tick, const std::function<void()>& flush) {
  long last = -1;
  for (;;) {
    bool got = false, stop = false;
    ClockTick newest;
    const bool ok = waiter.wait_until(
        [&] {
          for (ClockTick c; clock.take(c);) {
            if (c.stop) {
              stop = true;
            } else if (c.step >= last && c.step >= newest.step) {  // >= last: a repeat is answered again
              newest = c;
              got = true;
            }
          }
          return got || stop;
        },
        waiter.after(last < 0 ? timeouts.startup_s : timeouts.step_s));
    if (stop) return ClockEnd::Stopped;
    if (!ok) {
      if (waiter.stop_requested()) return ClockEnd::Interrupted;
      throw PeerTimeout("no clock tick from kairos-plant after step " + std::to_string(last) + " within " +
                        seconds(last < 0 ? timeouts.startup_s : timeouts.step_s) + " s");
    }
    on_tick(newest.step, newest.t);
    last = newest.step;
    if (last >= steps) {
      flush();
      waiter.wait_until(
          [&] {
            for (ClockTick c; clock.take(c);) stop = stop || c.stop;
            return stop;
          },
          waiter.after(timeouts.step_s));
      return ClockEnd::Finished;
    }
  }
}

PeriodClock::PeriodClock(const StepWaiter& waiter, double dt)
    : waiter_(waiter),
      period_(std::chrono::duration_cast<Clock::duration>(std::chrono::nanoseconds(std::llround(dt * 1e9)))),
      tick_(waiter.now()) {}

void PeriodClock::next() {
  tick_ += period_;
  if (waiter_.now() > tick_ + period_) {
    ++overruns_;
    tick_ = waiter_.now();  // do not try to catch up in a burst
  }
}

}  // namespace kairos::dds
