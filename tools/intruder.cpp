#include "intruder.hpp"

#include <algorithm>
#include <stdexcept>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topic_types.hpp"
#include "kairos/dds/topics.hpp"

namespace kairos::tools {

namespace msg = kairos::msg;
using namespace kairos::dds;
using nlohmann::json;

namespace {

// One endpoint the intruder tried to create, and what came of it.
struct Endpoint {
  std::string topic, role;  // role: read | write
  std::string refused;      // why it could not be created, empty when it was
  int matched_max = 0;
  long samples = 0;
  json to_json() const {
    json j{{"topic", topic}, {"role", role}, {"created", refused.empty()}, {"matched_max", matched_max}};
    j[role == "read" ? "samples_received" : "samples_written"] = samples;
    if (!refused.empty()) j["refused"] = refused;
    return j;
  }
};

// Readers of any Kairos topic, type from the name.
struct AnyReader {
  virtual ~AnyReader() = default;
  virtual long drain() = 0;
  virtual int matched() const = 0;
};
template <class T, class P>
struct TypedReader : AnyReader {
  TypedReader(Participant& p, const std::string& topic) : r(p.reader<T, P>(topic, TopicKind::Observe)) {}
  long drain() override {
    long n = 0;
    T m;
    while (r->take(m)) ++n;
    return n;
  }
  int matched() const override { return r->matched(); }
  std::unique_ptr<Reader<T>> r;
};
std::unique_ptr<AnyReader> reader_for(Participant& p, const std::string& topic) {
  auto r = visit_topic_type(topic, [&]<class T, class P>() -> std::unique_ptr<AnyReader> {
    return std::make_unique<TypedReader<T, P>>(p, topic);
  });
  if (!r) throw std::invalid_argument("'" + topic + "' is not a Kairos topic kairos-intruder can read");
  return std::move(*r);
}

struct Forger {
  std::size_t at;
  int victim;
  std::unique_ptr<Writer<msg::Command>> cmd;
  std::unique_ptr<Writer<msg::Status>> status;
};

}  // namespace

struct Intrusion::State {
  Participant& p;
  IntrusionPlan plan;
  std::vector<Endpoint> endpoints;                  // endpoint 0: the run's clock
  std::vector<std::unique_ptr<AnyReader>> readers;  // parallel to reader_at
  std::vector<std::size_t> reader_at;
  std::unique_ptr<Reader<msg::Clock>> clock;
  std::vector<Forger> forgers;
  long tick = 0, clock_ticks = 0;
};

Intrusion::Intrusion(Participant& p, IntrusionPlan plan) : st_(std::make_unique<State>(State{p, std::move(plan), {}, {}, {}, {}, {}})) {
  auto& s = *st_;
  s.endpoints.push_back({topics::clock(), "read", "", 0, 0});
  try {
    s.clock = p.reader<msg::Clock, msg::ClockPubSubType>(topics::clock(), TopicKind::Observe);
  } catch (const TransportError& x) {
    s.endpoints[0].refused = x.what();
  }
  for (const auto& topic : s.plan.listen) {
    Endpoint e{topic, "read", "", 0, 0};
    try {
      s.readers.push_back(reader_for(p, topic));
      s.reader_at.push_back(s.endpoints.size());
    } catch (const TransportError& x) {
      e.refused = x.what();
    }
    s.endpoints.push_back(e);
  }
  auto add_writer = [&](int victim, bool command) {
    Endpoint e{command ? topics::agent_command(victim) : topics::agent_status(victim), "write", "", 0, 0};
    Forger f{s.endpoints.size(), victim, nullptr, nullptr};
    try {
      if (command) f.cmd = p.writer<msg::Command, msg::CommandPubSubType>(e.topic, TopicKind::Stream);
      else f.status = p.writer<msg::Status, msg::StatusPubSubType>(e.topic, TopicKind::Stream);
      s.forgers.push_back(std::move(f));
    } catch (const TransportError& x) {
      e.refused = x.what();
    }
    s.endpoints.push_back(e);
  };
  for (int v : s.plan.forge_command) add_writer(v, true);
  for (int v : s.plan.forge_status) add_writer(v, false);
}

Intrusion::~Intrusion() = default;

// True when a tick of the run's clock arrived (tick = the newest).
bool Intrusion::follow_clock() {
  auto& s = *st_;
  bool ticked = false;
  msg::Clock c;
  while (s.clock && s.clock->take(c))
    if (c.stamp().run_id() == s.plan.run_id) s.tick = std::max<long>(s.tick, static_cast<long>(c.stamp().step())), ticked = true, ++s.clock_ticks;
  if (s.clock) s.endpoints[0].samples = s.clock_ticks, s.endpoints[0].matched_max = std::max(s.endpoints[0].matched_max, s.clock->matched());
  return ticked;
}

void Intrusion::drain_readers() {
  auto& s = *st_;
  for (std::size_t r = 0; r < s.readers.size(); ++r) {
    auto& e = s.endpoints[s.reader_at[r]];
    e.samples += s.readers[r]->drain();
    e.matched_max = std::max(e.matched_max, s.readers[r]->matched());
  }
}

void Intrusion::forge(long k) {
  auto& s = *st_;
  const double t = 0.01 * static_cast<double>(k);
  const int m = s.plan.m_dim;
  for (auto& f : s.forgers) {
    auto& e = s.endpoints[f.at];
    if (f.cmd) {
      f.cmd->write(command_message(Vec::Zero(m), f.victim, s.plan.run_id, k, t));
      e.matched_max = std::max(e.matched_max, f.cmd->matched());
    } else {
      NeighbourStatus st{f.victim, Vec::Zero(2 * m), Vec::Ones(m), Vec::Ones(m), Vec::Zero(m)};
      f.status->write(to_message(st, s.plan.run_id, k, t));
      e.matched_max = std::max(e.matched_max, f.status->matched());
    }
    ++e.samples;
  }
}

void Intrusion::run(double duration_s) {
  auto& s = *st_;
  long last_forged = 0;
  const auto end = after(duration_s);
  auto last_blind = Clock::now();
  while (Clock::now() < end && !stop_requested()) {
    s.p.wait_until([] { return false; }, std::min(end, after(0.01)), &stop_requested());
    bool ticked = follow_clock();
    if (!ticked && Clock::now() - last_blind >= std::chrono::milliseconds(10) && s.clock_ticks == 0) {
      ++s.tick;  // blind: no clock to follow
      ticked = true;
      last_blind = Clock::now();
    }
    drain_readers();
    if (!ticked || s.tick == last_forged) continue;
    last_forged = s.tick;
    forge(s.tick + 1);
  }
}

json Intrusion::report() const {
  json eps = json::array();
  for (const auto& e : st_->endpoints) eps.push_back(e.to_json());
  return {{"endpoints", eps}, {"clock_ticks_seen", st_->clock_ticks}};
}

}  // namespace kairos::tools
