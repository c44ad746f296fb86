// kairos-intruder: a participant that is not part of a run tries to join its
// bus: it listens on topics and forges commands or statuses of followers,
// with no identity, a valid identity that lacks the permission, an identity
// from another CA, or authentication without access control. It reports as
// JSON what DDS let it do, so that an experiment (or a test) can show what
// DDS-Security refuses and what an unsecured bus lets through.
//
// It follows the run's clock when it can read it and forges the sample of
// step k+1 on tick k, as kairos-attacker's spoofing does; when it cannot,
// it forges steps 1, 2, ... every 10 ms.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/messages.hpp"
#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topic_types.hpp"
#include "kairos/dds/topics.hpp"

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

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "kairos-intruder: try to join a Kairos run's bus from outside it and report what DDS allowed, as JSON.\n"
      "  kairos-intruder --run-id ID --forge-command 2 --listen kairos/plant/state/2            (no identity)\n"
      "  kairos-intruder --run-id ID --security DIR --identity attacker --forge-command 2      (no permission)\n"
      "  kairos-intruder --run-id ID --security OTHER_CA_DIR --identity agent-2 --forge-command 2\n"
      "Exit 0 when the report was written (whatever DDS allowed); 3 when its own security files fail the\n"
      "checks; 2 on bad usage; 5 when the participant cannot be created."};
  std::string transport = "default", security_dir, identity, report_path;
  int domain = 0, m_dim = 2;
  unsigned long long run_id = 1;
  double duration = 5.0;
  bool auth_only = false;
  std::vector<int> forge_command, forge_status;
  std::vector<std::string> listen;
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--run-id", run_id, "the run to intrude on (its partition and message stamps)")->required();
  app.add_option("--transport", transport, "Fast DDS profile: default, udp, or an XML file")->capture_default_str();
  app.add_option("--security", security_dir, "DDS-Security artifacts directory to take the identity from (none: unsecured)");
  app.add_option("--identity", identity, "identity in --security (e.g. attacker, agent-2)");
  app.add_flag("--auth-only", auth_only,
               "with --security: load the authentication and crypto plugins but no access control, so the local\n"
               "permission check is skipped and only the peers can refuse");
  app.add_option("--forge-command", forge_command, "write forged zero commands on kairos/agent/<i>/cmd (repeatable)");
  app.add_option("--forge-status", forge_status, "write forged zero statuses on kairos/agent/<i>/status (repeatable)");
  app.add_option("--listen", listen, "read a topic and count what arrives (repeatable)");
  app.add_option("--m", m_dim, "input dimension m of the forged samples (n = 2m)")->check(CLI::Range(1, 64))->capture_default_str();
  app.add_option("--duration", duration, "seconds to try")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--report", report_path, "write the JSON report here (default: stdout)");
  try {
    app.parse(argc, argv);
    if (!security_dir.empty() && identity.empty()) throw CLI::ValidationError("--identity", "needed with --security");
    if (auth_only && security_dir.empty()) throw CLI::ValidationError("--auth-only", "needs --security");
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  install_stop_handlers();
  json report{{"run_id", run_id}, {"domain", domain}, {"security", security_dir.empty() ? json(nullptr) : json(security_dir)},
              {"identity", identity.empty() ? json(nullptr) : json(identity)}, {"auth_only", auth_only}};
  auto emit = [&]() {
    const std::string text = report.dump(2) + "\n";
    if (report_path.empty()) std::fputs(text.c_str(), stdout);
    else std::ofstream(report_path) << text;
  };
  std::unique_ptr<Participant> p;
  try {
    ParticipantOptions po =
        tool_participant_options(domain, "kairos-intruder", transport, topics::run_partition(run_id), security_dir, identity);
    po.security_without_access_control = auth_only;
    p = std::make_unique<Participant>(po);
  } catch (const kairos::security::SecurityError& e) {
    std::fprintf(stderr, "kairos-intruder: security: %s\n", e.what());
    return kairos::dds::kExitSecurity;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kairos-intruder: %s\n", e.what());
    return kairos::dds::kExitTransport;
  }

  std::vector<Endpoint> endpoints;
  std::vector<std::unique_ptr<AnyReader>> readers;  // parallel to the read endpoints
  std::vector<std::size_t> reader_at;
  auto add_reader = [&](const std::string& topic) {
    Endpoint e{topic, "read", "", 0, 0};
    try {
      readers.push_back(reader_for(*p, topic));
      reader_at.push_back(endpoints.size());
    } catch (const TransportError& x) {
      e.refused = x.what();
    } catch (const std::invalid_argument& x) {
      std::fprintf(stderr, "kairos-intruder: %s\n", x.what());
      std::exit(2);
    }
    endpoints.push_back(e);
  };
  // The run's clock, followed for its step numbers (endpoint 0).
  std::unique_ptr<Reader<msg::Clock>> clock;
  endpoints.push_back({topics::clock(), "read", "", 0, 0});
  try {
    clock = p->reader<msg::Clock, msg::ClockPubSubType>(topics::clock(), TopicKind::Observe);
  } catch (const TransportError& x) {
    endpoints[0].refused = x.what();
  }
  for (const auto& t : listen) add_reader(t);

  struct Forger {
    std::size_t at;
    int victim;
    std::unique_ptr<Writer<msg::Command>> cmd;
    std::unique_ptr<Writer<msg::Status>> status;
  };
  std::vector<Forger> forgers;
  auto add_writer = [&](int victim, bool command) {
    Endpoint e{command ? topics::agent_command(victim) : topics::agent_status(victim), "write", "", 0, 0};
    Forger f{endpoints.size(), victim, nullptr, nullptr};
    try {
      if (command) f.cmd = p->writer<msg::Command, msg::CommandPubSubType>(e.topic, TopicKind::Stream);
      else f.status = p->writer<msg::Status, msg::StatusPubSubType>(e.topic, TopicKind::Stream);
      forgers.push_back(std::move(f));
    } catch (const TransportError& x) {
      e.refused = x.what();
    }
    endpoints.push_back(e);
  };
  for (int v : forge_command) add_writer(v, true);
  for (int v : forge_status) add_writer(v, false);

  long tick = 0, last_forged = 0, clock_ticks = 0;
  const auto end = after(duration);
  auto last_blind = Clock::now();
  while (Clock::now() < end && !stop_requested()) {
    p->wait_until([] { return false; }, std::min(end, after(0.01)), &stop_requested());
    bool ticked = false;
    msg::Clock c;
    while (clock && clock->take(c))
      if (c.stamp().run_id() == run_id) tick = std::max<long>(tick, static_cast<long>(c.stamp().step())), ticked = true, ++clock_ticks;
    if (clock) endpoints[0].samples = clock_ticks, endpoints[0].matched_max = std::max(endpoints[0].matched_max, clock->matched());
    if (!ticked && Clock::now() - last_blind >= std::chrono::milliseconds(10) && clock_ticks == 0) {
      ++tick;  // blind: no clock to follow
      ticked = true;
      last_blind = Clock::now();
    }
    for (std::size_t r = 0; r < readers.size(); ++r) {
      auto& e = endpoints[reader_at[r]];
      e.samples += readers[r]->drain();
      e.matched_max = std::max(e.matched_max, readers[r]->matched());
    }
    if (!ticked || tick == last_forged) continue;
    last_forged = tick;
    const long k = tick + 1;
    const double t = 0.01 * static_cast<double>(k);
    for (auto& f : forgers) {
      auto& e = endpoints[f.at];
      if (f.cmd) {
        f.cmd->write(kairos::dds::command_message(kairos::Vec::Zero(m_dim), f.victim, run_id, k, t));
        e.matched_max = std::max(e.matched_max, f.cmd->matched());
      } else {
        kairos::NeighbourStatus st{f.victim, kairos::Vec::Zero(2 * m_dim), kairos::Vec::Ones(m_dim), kairos::Vec::Ones(m_dim),
                                          kairos::Vec::Zero(m_dim)};
        f.status->write(kairos::dds::to_message(st, run_id, k, t));
        e.matched_max = std::max(e.matched_max, f.status->matched());
      }
      ++e.samples;
    }
  }
  json eps = json::array();
  for (const auto& e : endpoints) eps.push_back(e.to_json());
  report["endpoints"] = eps;
  report["clock_ticks_seen"] = clock_ticks;
  emit();
  return 0;
}
