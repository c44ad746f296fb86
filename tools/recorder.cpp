#include "recorder.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>

#include "cdr.hpp"
#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topic_types.hpp"
#include "kairos/dds/topics.hpp"

namespace kairos::tools {

namespace msg = kairos::msg;
using namespace kairos::dds;

namespace {

// One recorded topic: its reader and what moves its samples into the file.
struct Channel {
  std::string topic;
  std::function<long(RecordingWriter&, bool& stop_seen)> drain;  ///< samples added
  std::function<int()> matched;
};

template <class T, class P>
Channel channel(Participant& p, const std::string& topic, TopicKind kind, unsigned long long run_id) {
  auto reader = std::shared_ptr<Reader<T>>(p.reader<T, P>(topic, kind));
  auto m = std::make_shared<T>();
  auto cdr = std::make_shared<std::vector<unsigned char>>();
  Channel c{topic, nullptr, [reader] { return reader->matched(); }};
  c.drain = [reader, m, cdr, topic, run_id](RecordingWriter& w, bool& stop_seen) {
    long n = 0;
    long long written = 0;
    while (!w.full() && reader->take(*m, nullptr, &written)) {
      if (m->stamp().run_id() != run_id) continue;
      int follower = 0;
      if constexpr (requires { m->follower(); }) follower = m->follower();
      if constexpr (std::is_same_v<T, msg::Clock>) stop_seen = stop_seen || m->action() == msg::CLOCK_STOP;
      to_cdr<T, P>(*m, *cdr);
      if (w.add(topic, unix_now_ns(), m->stamp().step(), follower, *cdr, written)) ++n;
    }
    return n;
  };
  return c;
}

}  // namespace

int record(Participant& p, RecordingWriter& file, const std::vector<std::string>& topics, const RecorderOptions& o) {
  const TopicKind kind = o.mode == "lockstep" ? TopicKind::Record : TopicKind::Observe;
  std::vector<Channel> channels;
  auto subscribe = [&](const std::string& t) {
    channels.push_back(*visit_topic_type(t, [&]<class T, class P>() {
      return channel<T, P>(p, t, std::is_same_v<T, msg::Report> ? TopicKind::Report : kind, o.run_id);
    }));
  };
  const bool gated = !o.gate.empty() && std::find(topics.begin(), topics.end(), topics::clock()) != topics.end();
  for (const auto& t : topics)
    if (!gated || t != topics::clock()) subscribe(t);
  if (!o.quiet) std::fprintf(stderr, "kairos-record: recording %zu topics of run %llu\n", topics.size(), o.run_id);
  bool stop_seen = false;
  if (gated) {
    const auto missing = [&] {
      std::vector<std::string> m;
      for (const auto& g : o.gate) {
        auto c = std::find_if(channels.begin(), channels.end(), [&](const Channel& ch) { return ch.topic == g; });
        if (c != channels.end() && c->matched() < 1) m.push_back(g);
      }
      return m;
    };
    const bool all = p.wait_until([&] {
      for (auto& c : channels) c.drain(file, stop_seen);
      return missing().empty();
    }, after(o.gate_timeout), &stop_requested());
    if (!all && !stop_requested()) {
      std::string list;
      for (const auto& t : missing()) list += (list.empty() ? "" : ", ") + t;
      std::fprintf(stderr, "kairos-record: warning: after %.0f s still no writer on %s; reading the clock anyway (samples "
                   "written before those writers match may be missing)\n", o.gate_timeout, list.c_str());
    }
    subscribe(topics::clock());
    if (!o.quiet && all) std::fprintf(stderr, "kairos-record: every writer of the gate matched; reading the clock\n");
  }
  const auto start = Clock::now(), end = after(o.duration > 0 ? o.duration : 1e12);
  auto progress = start;
  auto last_sample = Clock::now(), last_writer = Clock::now();
  bool had_writers = false;
  for (;;) {
    // Take on every arrival, commit every 20 ms. In lockstep a writer waits while
    // this reader lags its 256 samples (participant.hpp), so lagging slows the run.
    p.wait_until([&] {
      for (auto& c : channels)
        if (c.drain(file, stop_seen) > 0) last_sample = Clock::now();
      return false;
    }, after(0.02), &stop_requested());
    file.commit();
    if (file.full()) {
      std::fprintf(stderr, "kairos-record: the recording reached --max-mb %.0f; stopped recording at %lld samples\n", o.max_mb,
                   file.samples());
      return kExitFailure;
    }
    int matched = 0;
    for (auto& c : channels) matched += c.matched();
    if (matched > 0) last_writer = Clock::now(), had_writers = true;
    // Everything gone for 5 s (the run ended without a stop reaching us): stop too.
    if (had_writers && Clock::now() - last_writer > std::chrono::seconds(5)) {
      std::fprintf(stderr, "kairos-record: every writer of the run is gone for 5 s, and no stop was received\n");
      break;
    }
    // After the clock's stop: until the run's writers are gone, or 5 s without a sample.
    if (stop_seen && (matched == 0 || Clock::now() - last_sample > std::chrono::seconds(5))) {
      if (!o.quiet) std::fprintf(stderr, "kairos-record: the run stopped (%s)\n", matched == 0 ? "its writers are gone" : "no sample for 5 s");
      break;
    }
    if (stop_requested() || Clock::now() >= end) break;
    if (!o.quiet && Clock::now() - progress > std::chrono::seconds(5)) {
      progress = Clock::now();
      std::fprintf(stderr, "kairos-record: %lld samples, %.1f MB\n", file.samples(), static_cast<double>(file.bytes()) / 1e6);
    }
  }
  for (auto& c : channels) c.drain(file, stop_seen);  // what came after the last wake-up
  file.commit();
  if (!o.quiet) std::fprintf(stderr, "kairos-record: %lld samples recorded\n", file.samples());
  return stop_requested() ? kExitInterrupted : kExitOk;
}

}  // namespace kairos::tools
