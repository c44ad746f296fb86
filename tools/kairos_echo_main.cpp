// kairos-echo: prints the samples of any Kairos topic of a running system,
// one JSON object a line (like `ros2 topic echo`), or with --graph the
// discovery graph: every participant of the run with its readers and writers.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/discovery.hpp"
#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topic_types.hpp"
#include "kairos/dds/topics.hpp"
#include "cdr.hpp"
#include "recording.hpp"
#include "sample_json.hpp"

namespace msg = kairos::msg;
using namespace kairos::dds;
using nlohmann::json;
using kairos::tools::to_json;

namespace {

template <class T, class P>
int echo(Participant& p, const std::string& topic, long count, double duration) {
  auto r = p.reader<T, P>(topic, TopicKind::Observe);
  long printed = 0;
  T m;
  const auto end = after(duration > 0 ? duration : 1e9);
  while (!stop_requested() && (count <= 0 || printed < count)) {
    p.wait_until([&] {
      bool any = false;
      while ((count <= 0 || printed < count) && r->take(m)) {
        std::printf("%s\n", to_json(m, topic).dump().c_str());
        ++printed;
        any = true;
      }
      if (any) std::fflush(stdout);
      return false;
    }, std::min(end, after(0.2)), &stop_requested());
    if (Clock::now() >= end) break;
  }
  return 0;
}

// --from FILE: a recording's samples (of `topic` only, when given), each with its receive time.
int echo_recording(const std::string& path, const std::string& topic, long count) {
  kairos::tools::RecordingReader file(path);
  long printed = 0, bad = 0;
  file.for_each(topic, [&](const kairos::tools::RecordedSample& s) {
    const auto line = visit_topic_type(s.topic, [&]<class T, class P>() -> std::optional<json> {
      T m;
      if (!kairos::tools::from_cdr<T, P>(s.cdr, m)) return std::nullopt;
      return to_json(m, s.topic);
    });
    if (!line || !*line) {
      ++bad;
      return true;
    }
    json j = **line;
    j["received_unix_ns"] = s.received_unix_ns;
    std::printf("%s\n", j.dump().c_str());
    return count <= 0 || ++printed < count;
  });
  if (bad) std::fprintf(stderr, "kairos-echo: %ld sample(s) of %s could not be decoded\n", bad, path.c_str());
  return bad ? kExitFailure : 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "kairos-echo: watch a running Kairos system.\n"
      "  kairos-echo [--run-id ID] TOPIC     print every sample of TOPIC as a JSON line\n"
      "  kairos-echo --graph [--run-id ID]   print the discovered participants with their readers and writers\n"
      "  kairos-echo --from FILE [TOPIC]     print a kairos-record recording (every topic, or TOPIC)\n"
      "Topics: kairos/plant/state/<i>, kairos/leader/state, kairos/agent/<i>/status, kairos/agent/<i>/cmd,\n"
      "kairos/agent/<i>/report, kairos/attack/<i>, kairos/clock. Readers are best-effort, so watching never\n"
      "slows a run. The run id is printed by kairos-launch and stored in summary.json (run_id)."};
  std::string topic, transport = "default", security_dir, identity = "observer", from;
  int domain = 0;
  unsigned long long run_id = 0;
  long count = 0;
  double duration = 0;
  bool graph = false;
  app.add_option("topic", topic, "topic to print");
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--run-id", run_id, "only this run (default: every run on the domain)");
  app.add_option("--transport", transport, "Fast DDS profile: default (UDP), udp, shm, discovery-client, or an XML file")->capture_default_str();
  app.add_option("--count,-n", count, "stop after this many samples");
  app.add_option("--duration", duration, "stop after this many seconds");
  app.add_option("--security", security_dir, "DDS-Security artifacts of the run (a secure run shows nothing to an unsecured reader)");
  app.add_option("--identity", identity, "identity to use from --security (a read-only one)")->capture_default_str();
  app.add_option("--from", from, "print this recording (kairos-record) instead of a running system");
  app.add_flag("--graph", graph, "print the discovery graph (after --duration, default 2 s) instead of samples");
  try {
    app.parse(argc, argv);
    if (!graph && from.empty() && topic.empty()) throw CLI::ValidationError("topic", "name a topic, or use --graph");
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : 2;
  }
  install_stop_handlers();
  try {
    if (!from.empty()) return echo_recording(from, topic, count);
    const std::string partition = run_id ? topics::run_partition(run_id) : "kairos.*";
    ParticipantOptions po = tool_participant_options(domain, "kairos-echo", transport, partition, security_dir, identity);
    DiscoveryObserver observer(partition);
    if (graph) po.discovery_listener = &observer;
    Participant p(po);
    if (graph) {
      p.wait_until([] { return false; }, after(duration > 0 ? duration : 2.0), &stop_requested());
      auto g = observer.graph();  // every participant but this one
      g.erase("kairos-echo");
      std::printf("%s\n", g.dump(2).c_str());
      return 0;
    }
    if (const auto code = visit_topic_type(topic, [&]<class T, class P>() { return echo<T, P>(p, topic, count, duration); }))
      return *code;
    std::fprintf(stderr, "kairos-echo: '%s' is not a Kairos topic (see --help)\n", topic.c_str());
    return 2;
  } catch (const kairos::security::SecurityError& e) {
    std::fprintf(stderr, "kairos-echo: security: %s\n", e.what());
    return kairos::dds::kExitSecurity;
  } catch (const kairos::tools::RecordingError& e) {
    std::fprintf(stderr, "kairos-echo: %s\n", e.what());
    return kairos::dds::kExitFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kairos-echo: %s\n", e.what());
    return kairos::dds::kExitTransport;
  }
}
