#include "preflight.hpp"

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "../netns.hpp"
#include "kairos/dds/participant.hpp"
#include "kairos/dds/topics.hpp"
#include "kairos/files.hpp"
#include "kairos/process_names.hpp"
#include "kairos/security/artifacts.hpp"
#include "topic_selection.hpp"

namespace fs = std::filesystem;

namespace kairos::tools {

bool security_on(const LaunchOptions& o, const Scenario& s) { return o.secure || s.security || !o.security_dir.empty(); }

std::vector<std::string> identities_needed(const Scenario& s) {
  std::vector<std::string> needed{"plant", "leader", "observer"};
  if (s.has_attacker()) needed.push_back("attacker");
  for (int i = 1; i <= s.followers_count(); ++i) needed.push_back(security::agent_identity(i));
  return needed;
}

std::string prepare_security(const LaunchOptions& o, const Scenario& s, const std::string& run_dir) {
  if (!security_on(o, s)) return "";
  if (o.discovery == "server")
    throw std::invalid_argument(
        "--discovery server with DDS-Security is not supported: fast-discovery-server runs without an identity,\n"
        "so secure clients never authenticate with it (docs/security.md); use multicast discovery");
  const std::string dir = fs::absolute(o.security_dir.empty() ? (fs::path(run_dir) / "security") : fs::path(o.security_dir)).string();
  if (o.security_dir.empty()) {
    security::MakeOptions mo;
    mo.valid_days = o.valid_days;
    const auto made = security::make_artifacts(s, dir, mo);
    if (!o.quiet) std::fprintf(stderr, "kairos-launch: DDS-Security on; %zu artifacts made in %s\n", made.size(), dir.c_str());
  }
  for (const auto& id : identities_needed(s)) security::check_identity(security::identity_files(dir, id));
  return dir;
}

std::vector<Child> plan_processes(const LaunchOptions& o, const Scenario& s, const std::string& bin, const std::string& scenario_file,
                                  const std::string& dir, double scale, unsigned long long run_id, const std::string& security_dir) {
  char scale_text[32];
  std::snprintf(scale_text, sizeof scale_text, "%.17g", scale);
  auto args = [&](std::vector<std::string> argv) {
    for (const std::string& a :
         {std::string("--scenario"), scenario_file, std::string("--run-dir"), dir, std::string("--domain"), std::to_string(o.domain),
          std::string("--run-id"), std::to_string(run_id), std::string("--scale"), std::string(scale_text), std::string("--mode"),
          o.mode, std::string("--transport"), o.transport, std::string("--startup-timeout"), std::to_string(o.startup_timeout),
          std::string("--step-timeout"), std::to_string(o.step_timeout), std::string("--security"),
          security_dir.empty() ? std::string("off") : security_dir})
      argv.push_back(a);
    return argv;
  };
  // --realtime-priority: the plant, which paces the run, one above the
  // agents, so that an agent's long computation (a hand-over's evaluation)
  // cannot delay a period on a busy core. The attacker and the leader one
  // below once the run is under way (settling, below), so that they do not
  // take a core from the agents while these compute the step: the plant
  // needs the attack samples only at the period's end, and in real time the
  // leader publishes x0(k+1) a period ahead, on tick k (docs/benchmarks.md:
  // the attacker lowered, command latency p99 1.87 -> 1.56 ms; the leader
  // ahead and lowered, 2.11 -> 1.68 ms).
  auto priority = [&](std::vector<std::string> argv, int boost) {
    if (o.realtime_priority > 0)
      argv.insert(argv.end(), {"--realtime-priority", std::to_string(std::clamp(o.realtime_priority + boost, 1, 99))});
    return argv;
  };
  // One below the agents once the run is under way; at the agents' priority
  // through the start-up, when one level below got no core for its first
  // periods (x0 and u_a missing at steps 0-5).
  auto settling = [&](std::vector<std::string> argv) {
    argv = priority(std::move(argv), 0);
    if (o.realtime_priority > 1) argv.insert(argv.end(), {"--settled-priority", std::to_string(o.realtime_priority - 1)});
    return argv;
  };
  std::vector<Child> children;
  children.push_back({"kairos-plant", priority(args({bin + "/kairos-plant"}), 1)});
  // In lockstep the leader answers tick k with x0(k), on the critical path: it keeps the agents' level.
  children.push_back({"kairos-leader", o.mode == "realtime" ? settling(args({bin + "/kairos-leader"}))
                                                            : priority(args({bin + "/kairos-leader"}), 0)});
  if (s.has_attacker()) children.push_back({"kairos-attacker", settling(args({bin + "/kairos-attacker"}))});
  for (int i = 1; i <= s.followers_count(); ++i)
    children.push_back({process_names::agent(i), priority(args({bin + "/kairos-agent", "--id", std::to_string(i)}), 0)});
  return children;
}

std::string recording_path(const std::string& dir) { return (fs::path(dir) / "bus.sqlite").string(); }

bool add_recorder(std::vector<Child>& children, const LaunchOptions& o, const Scenario& s, const std::string& bin,
                  const std::string& dir, unsigned long long run_id, const std::string& security_dir) {
  const auto recorded = recorded_topics(s.followers_count(), o.record_topics);
  if (recorded.empty())
    throw std::invalid_argument("--record-topics matches no topic of a run with " + std::to_string(s.followers_count()) +
                                " followers (topics are kairos/clock, kairos/leader/state, kairos/plant/state/<i>, "
                                "kairos/agent/<i>/{status,cmd,report}, kairos/attack/<i>)");
  Child rec{"kairos-record",
            {bin + "/kairos-record", "--out", recording_path(dir), "--run-id", std::to_string(run_id), "--followers",
             std::to_string(s.followers_count()), "--domain", std::to_string(o.domain), "--mode", o.mode, "--transport", o.transport}};
  if (!o.record_topics.empty()) {
    std::string list;
    for (const auto& t : o.record_topics) list += (list.empty() ? "" : ",") + t;
    rec.argv.insert(rec.argv.end(), {"--topics", list});
  }
  if (!security_dir.empty()) rec.argv.insert(rec.argv.end(), {"--security", security_dir, "--identity", "observer"});
  // The gate: the stream topics that will have a writer before step 0 (not
  // the reports, which are written at the end and kept for late readers).
  // Real time too: its topics are volatile, so a reader matched after step k
  // never gets steps 0..k (under SCHED_FIFO, the default, the unprioritised
  // recorder matched as late as step 11).
  const bool gated = std::find(recorded.begin(), recorded.end(), dds::topics::clock()) != recorded.end();
  if (gated) {
    std::vector<std::string> writers = {dds::topics::leader_state()};
    for (int i = 1; i <= s.followers_count(); ++i) {
      writers.insert(writers.end(), {dds::topics::plant_state(i), dds::topics::agent_status(i), dds::topics::agent_command(i)});
      if (!s.attacks.empty()) writers.push_back(dds::topics::attack(i));  // the attacker writes them all
    }
    std::string gate;
    for (const auto& t : writers)
      if (std::find(recorded.begin(), recorded.end(), t) != recorded.end()) gate += (gate.empty() ? "" : ",") + t;
    rec.argv.insert(rec.argv.end(), {"--gate", gate, "--gate-timeout", std::to_string(o.startup_timeout)});
  }
  rec.service = true;
  rec.ends_after_run = true;
  rec.gates_start = gated;
  rec.ready_marker = "kairos-record: recording ";
  children.insert(children.begin(), rec);
  return gated;
}

void wait_for_clock_readers(std::vector<Child>& children, int n) {
  for (auto& c : children)
    if (c.name == "kairos-plant") c.argv.insert(c.argv.end(), {"--clock-readers", std::to_string(n)});
}

std::string add_discovery_server(std::vector<Child>& children, const std::string& dir, unsigned long long run_id, bool in_netns) {
  const std::string address = in_netns ? NetnsFabric::switch_address() : std::string("127.0.0.1");
  const int port = 20000 + static_cast<int>(run_id % 20000ULL);
  std::ifstream in(dds::profiles_file_for("discovery-client"));
  std::stringstream xml;
  xml << in.rdbuf();
  std::string text = xml.str();
  auto put = [&text](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    if (at != std::string::npos) text.replace(at, from.size(), to);
  };
  put("<address>127.0.0.1</address>", "<address>" + address + "</address>");
  put("<port>11811</port>", "<port>" + std::to_string(port) + "</port>");
  const std::string profile = (fs::path(dir) / "dds-discovery-client.xml").string();
  write_atomically(profile, text);
  for (auto& c : children)
    for (std::size_t a = 0; a + 1 < c.argv.size(); ++a)
      if (c.argv[a] == "--transport") c.argv[a + 1] = profile;
  Child server{"fast-discovery-server", {"/usr/bin/fast-discovery-server", "-i", "0", "-l", address, "-p", std::to_string(port)}};
  server.service = true;
  server.host = in_netns ? -1 : -2;
  children.insert(children.begin(), server);
  return profile;
}

}  // namespace kairos::tools
