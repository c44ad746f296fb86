// kairos-replay: republishes a kairos-record recording on its topics, at the
// pace it was received or as fast as the readers take it.
#include <CLI/CLI.hpp>

#include <chrono>
#include <cstdio>
#include <map>
#include <memory>
#include <thread>

#include "cdr.hpp"
#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topic_types.hpp"
#include "kairos/dds/topics.hpp"
#include "recording.hpp"

using namespace kairos::dds;
using namespace kairos::tools;

namespace {

// One replayed topic: its writer, and how a recorded sample becomes a write.
struct Outlet {
  std::function<bool(const RecordedSample&, unsigned long long run_id)> write;  ///< false: the sample does not decode
  std::function<int()> matched;
  std::function<void(double)> flush;
};

template <class T, class P>
Outlet outlet(Participant& p, const std::string& topic) {
  auto writer = std::shared_ptr<Writer<T>>(p.writer<T, P>(topic, TopicKind::Replay));
  auto m = std::make_shared<T>();
  return {[writer, m](const RecordedSample& s, unsigned long long run_id) {
            if (!from_cdr<T, P>(s.cdr, *m)) return false;
            m->stamp().run_id(run_id);
            writer->write(*m);
            return true;
          },
          [writer] { return writer->matched(); },
          [writer](double s) { writer->wait_acknowledged(std::chrono::milliseconds(static_cast<long>(s * 1000))); }};
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "kairos-replay: republishes a kairos-record recording on the topics it was recorded from, in the order received,\n"
      "at the pace received (--rate original, the default) or as fast as the readers acknowledge (--rate max).\n"
      "Samples keep their stamps; --run-id puts them in another run's partition with that run id. It first waits\n"
      "--wait seconds for at least one reader of every recorded topic."};
  std::string file, transport = "default", rate = "original";
  std::vector<std::string> only;
  int domain = -1;
  unsigned long long run_id = 0;
  double wait = 10;
  app.add_option("recording", file, "the recording (kairos-record --out)")->required();
  app.add_option("--rate", rate, "original or max")->check(CLI::IsMember({"original", "max"}))->capture_default_str();
  app.add_option("--run-id", run_id, "republish as this run (default: the recorded run id)");
  app.add_option("--domain", domain, "DDS domain id (default: the recorded one)")->check(CLI::Range(0, 232));
  app.add_option("--wait", wait, "seconds to wait for readers before publishing")->check(CLI::NonNegativeNumber)->capture_default_str();
  app.add_option("--transport", transport, "Fast DDS profile: default (UDP), udp, shm, discovery-client, or an XML file")->capture_default_str();
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitUsage;
  }
  install_stop_handlers();
  try {
    RecordingReader rec(file);
    const auto meta = rec.meta();
    if (!meta.count("run_id") || !meta.count("domain")) throw RecordingError(file + ": no run_id or domain in its meta table: not a kairos-record recording");
    if (!run_id) run_id = std::stoull(meta.at("run_id"));
    if (domain < 0) domain = std::stoi(meta.at("domain"));
    Participant p(tool_participant_options(domain, "kairos-replay", transport, topics::run_partition(run_id)));
    std::map<std::string, Outlet> outlets;
    for (const auto& [topic, n] : rec.counts()) {
      auto o = visit_topic_type(topic, [&]<class T, class P>() { return outlet<T, P>(p, topic); });
      if (!o) throw RecordingError(file + ": '" + topic + "' is not a Kairos topic");
      outlets.emplace(topic, std::move(*o));
    }
    const bool readers = p.wait_until([&] {
      for (auto& [t, o] : outlets)
        if (o.matched() < 1) return false;
      return true;
    }, after(wait), &stop_requested());
    if (!readers) std::fprintf(stderr, "kairos-replay: not every topic has a reader after %.0f s; publishing anyway\n", wait);
    long long written = 0, bad = 0, first_ns = -1;
    const auto start = Clock::now();
    rec.for_each("", [&](const RecordedSample& s) {
      if (stop_requested()) return false;
      if (first_ns < 0) first_ns = s.received_unix_ns;
      if (rate == "original") std::this_thread::sleep_until(start + std::chrono::nanoseconds(s.received_unix_ns - first_ns));
      Outlet& o = outlets.at(s.topic);
      if (!o.write(s, run_id)) return ++bad, true;
      ++written;  // at full speed, write() blocks while 256 samples wait for a reader's acknowledgment
      return true;
    });
    for (auto& [t, o] : outlets) o.flush(5.0);
    // Writers stay 1 s after the last acknowledgment, so that readers can take
    // the last samples before the writers leave (a precaution: its own effect
    // was not measured; the 20 ms heartbeat is what made replays complete).
    p.wait_until([] { return false; }, after(1.0), &stop_requested());
    std::fprintf(stderr, "kairos-replay: %lld samples republished from %s%s\n", written, file.c_str(),
                 bad ? (", " + std::to_string(bad) + " could not be decoded").c_str() : "");
    return stop_requested() ? kExitInterrupted : bad ? kExitFailure : kExitOk;
  } catch (const RecordingError& e) {
    std::fprintf(stderr, "kairos-replay: %s\n", e.what());
    return kExitFailure;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kairos-replay: %s\n", e.what());
    return kExitTransport;
  }
}
