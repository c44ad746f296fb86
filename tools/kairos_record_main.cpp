// kairos-record: records every sample of a running Kairos system's topics,
// with receive timestamps, into one SQLite file (recording.hpp), like
// `ros2 bag record`. Read it back with `kairos-echo --from FILE`, republish
// it with `kairos-replay FILE`.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cstdio>

#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topics.hpp"
#include "recorder.hpp"
#include "recording.hpp"

using namespace kairos::dds;
using namespace kairos::tools;

int main(int argc, char** argv) {
  CLI::App app{
      "kairos-record: records every sample of a running Kairos system into one SQLite file, with receive times.\n"
      "Start it before the run (or join late: in lockstep it then gets the last 256 samples of each stream first).\n"
      "In lockstep it cannot be overrun: a writer waits for it rather than drop a sample it lacks.\n"
      "It stops on Ctrl-C / SIGTERM, after --duration, or by itself once the plant's clock said stop and the\n"
      "run's writers are gone. Every ~20 ms it commits what it took, so a recording cut by kill -9 still opens\n"
      "and holds every sample up to its last commit. Read it with kairos-echo --from FILE, republish it with\n"
      "kairos-replay FILE, or open it with any SQLite tool (tables meta and samples; docs/interop.md)."};
  std::string out, transport = "default", security_dir, identity = "observer", mode = "lockstep";
  std::vector<std::string> patterns;
  int domain = 0, followers = 0;
  unsigned long long run_id = 0;
  double duration = 0, max_mb = 1024;
  bool quiet = false;
  app.add_option("--out", out, "the recording to create (an existing file is never overwritten)")->required();
  app.add_option("--run-id", run_id, "the run to record (kairos-launch prints it; summary.json run_id)")->required();
  app.add_option("--followers", followers, "followers of the run (its topics are kairos/agent/1..N/...)")->required()->check(CLI::Range(1, 64));
  app.add_option("--domain", domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--mode", mode, "the run's mode: lockstep (reliable, transient-local, keep-all readers) or realtime (best-effort, like kairos-echo)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))->capture_default_str();
  app.add_option("--topics", patterns, "record only these topics (shell patterns, e.g. 'kairos/agent/*/cmd'; default: every topic)")->delimiter(',');
  app.add_option("--max-mb", max_mb, "stop recording when the file reaches this size (MB)")->check(CLI::PositiveNumber)->capture_default_str();
  app.add_option("--duration", duration, "stop after this many seconds (default: when the run ends)");
  app.add_option("--transport", transport, "Fast DDS profile: default (UDP), udp, shm, discovery-client, or an XML file")->capture_default_str();
  app.add_option("--security", security_dir, "DDS-Security artifacts of a secure run");
  app.add_option("--identity", identity, "identity to use from --security (a read-only one)")->capture_default_str();
  std::vector<std::string> gate;
  double gate_timeout = 60;
  app.add_option("--gate", gate,
                 "start gate (kairos-launch --record sets it): subscribe the clock only once each of these topics\n"
                 "has a writer; a plant run with --clock-readers then waits for it, so nothing is written before every\n"
                 "writer is heard")->delimiter(',');
  app.add_option("--gate-timeout", gate_timeout, "seconds to wait for the gate's writers before reading the clock anyway")
      ->check(CLI::PositiveNumber)->capture_default_str();
  app.add_flag("-q,--quiet", quiet, "no progress lines");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? 0 : kExitUsage;
  }
  install_stop_handlers();
  try {
    const std::vector<std::string> names = recorded_topics(followers, patterns);
    if (names.empty()) throw std::invalid_argument("--topics matches no topic of a run with " + std::to_string(followers) + " followers");
    std::string list;
    for (const auto& t : names) list += (list.empty() ? "" : ",") + t;
    RecordingWriter file(out, {{"format", "kairos-recording 1"}, {"run_id", std::to_string(run_id)}, {"domain", std::to_string(domain)},
                               {"mode", mode}, {"followers", std::to_string(followers)}, {"topics", list},
                               {"started_unix_ns", std::to_string(unix_now_ns())}},
                         static_cast<long long>(max_mb * 1e6));
    Participant p(tool_participant_options(domain, "kairos-record", transport, topics::run_partition(run_id), security_dir, identity));
    for (const auto& g : gate)
      if (std::find(names.begin(), names.end(), g) == names.end())
        throw std::invalid_argument("--gate " + g + " is not a recorded topic of this run");
    return record(p, file, names, {run_id, mode, duration, max_mb, quiet, gate, gate_timeout});
  } catch (const kairos::security::SecurityError& e) {
    std::fprintf(stderr, "kairos-record: security: %s\n", e.what());
    return kExitSecurity;
  } catch (const RecordingError& e) {
    std::fprintf(stderr, "kairos-record: %s\n", e.what());
    return kExitFailure;
  } catch (const std::invalid_argument& e) {
    std::fprintf(stderr, "kairos-record: %s\n", e.what());
    return kExitUsage;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kairos-record: %s\n", e.what());
    return kExitTransport;
  }
}
