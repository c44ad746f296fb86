#include "options.hpp"

#include <cstdio>
#include <cstdlib>

#include "../netns.hpp"
#include "kairos/cli.hpp"
#include "kairos/dds/process.hpp"

namespace kairos::tools {

namespace {
// Options that act on the host (network namespaces, the kernel's neighbour table) and exit.
void add_host_options(CLI::App& app) {
  app.add_flag_callback("--cleanup-netns", [] {
    const auto left = NetnsFabric::leftovers();
    std::printf("removed %d leftover namespace(s)\n", NetnsFabric::remove(left));
    std::exit(0);
  }, "delete every network namespace named kairos-* (left by a launcher that was SIGKILLed) and exit");
  app.add_option_function<int>("--make-neighbour-room", [](int hosts) {
    try {
      if (!make_room_in_neighbour_table(hosts))
        std::printf("the kernel's IPv4 neighbour table has room for %d namespaces or containers\n", hosts);
      std::exit(0);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "kairos-launch: %s\n", e.what());
      std::exit(2);
    }
  }, "raise the kernel's IPv4 neighbour table limits (root) if HOSTS namespaces or containers on this host would\n"
     "overflow it, and exit: the table is shared by every namespace, and when it is full pairs of processes never\n"
     "reach each other (docs/deploy.md; namespace mode does this itself, deploy/containers.py calls it)")
      ->type_name("HOSTS")
      ->check(CLI::Range(1, 1000));
}

// "auto" by default: resolve_realtime_priority turns it into a number.
void add_realtime_priority_option(CLI::App& app, LaunchOptions& o) {
  app.add_option("--realtime-priority", o.realtime_priority_choice,
                 "run every process under SCHED_FIFO at this priority (1-99; the plant one above, the attacker and,\n"
                 "in real time, the leader one below once the run is under way) with memory locked, so that other\n"
                 "load on the host cannot delay a real-time step; needs root (or CAP_SYS_NICE, CAP_IPC_LOCK); 0: normal\n"
                 "scheduling. auto: " + std::to_string(kDefaultRealtimePriority) +
                 " with --mode realtime when this host allows it (else normal scheduling, with a warning\n"
                 "saying why), normal scheduling in lockstep. Measured here at 100 Hz: command latency p99 1.1-1.3 ms\n"
                 "at 50, 1.7-1.9 ms under normal scheduling (docs/benchmarks.md)")
      ->check([](const std::string& v) -> std::string {
        if (v == "auto") return "";
        char* end = nullptr;
        const long p = std::strtol(v.c_str(), &end, 10);
        if (v.empty() || *end != '\0' || p < 0 || p > 99) return "expected auto or a priority 0-99, got '" + v + "'";
        return "";
      })
      ->type_name("auto|0-99")
      ->capture_default_str();
}
}  // namespace

void add_launch_options(CLI::App& app, LaunchOptions& o) {
  app.add_option("--scenario", o.scenario, "scenario YAML file")->required();
  app.add_option("--out", o.out, "run directory (with --sweep, one per scale under it); required unless --make-security");
  auto* sc = app.add_option("--scale", o.scale, "initial formation-error scaling S")->check(kairos::non_negative("a scaling"));
  app.add_option("--sweep", o.sweep, "comma-separated scales, one distributed run each")->excludes(sc);
  app.add_option("--mode", o.mode, "lockstep (deterministic, equals kairos-sim) or realtime (paced at 1/Ts)")
      ->check(CLI::IsMember({"lockstep", "realtime"}))->capture_default_str();
  app.add_option("--transport", o.transport,
                 "Fast DDS profile: default (UDP only), udp, shm (shared memory + UDP), discovery-client, or an XML file")
      ->capture_default_str();
  app.add_option("--domain", o.domain, "DDS domain id")->check(CLI::Range(0, 232))->capture_default_str();
  app.add_option("--run-id", o.run_id, "run id (default: random)");
  app.add_option("--set", o.sets, "override a scenario field, key=value (repeatable; a list value replaces the whole list)");
  app.add_option("--startup-timeout", o.startup_timeout, "seconds for every peer to appear")->capture_default_str();
  app.add_option("--step-timeout", o.step_timeout, "seconds a process waits for a peer within a step")->capture_default_str();
  app.add_option("--max-wall", o.max_wall, "seconds the whole run may take (default: from the horizon)");
  app.add_option("--bin-dir", o.bin_dir, "where the kairos-* executables are (default: next to kairos-launch)");
  app.add_flag("--no-plots", o.no_plots, "do not draw figures");
  app.add_flag("--restart-crashed", o.restart_crashed,
               "restart an agent killed by a signal (e.g. kill -9) with --resume from its checkpoint, instead of\n"
               "stopping the run");
  app.add_option("--max-restarts", o.max_restarts, "restarts per agent with --restart-crashed")->capture_default_str();
  app.add_option("--isolation", o.isolation,
                 "none (every process on this host's network) or netns (each process in its own network namespace,\n"
                 "joined by a bridge the launcher creates and always removes; UDP only; needs root)")
      ->check(CLI::IsMember({"none", "netns"}))->capture_default_str();
  app.add_option("--discovery", o.discovery,
                 "multicast (SPDP) or server (the launcher starts fast-discovery-server and every process is its client)")
      ->check(CLI::IsMember({"multicast", "server"}))->capture_default_str();
  app.add_option("--partition", o.partitions,
                 "namespace mode: cut a process off the network on [FROM, TO) s of run time (its interface down),\n"
                 "NAME:FROM:TO, e.g. kairos-agent-2:5:8 (repeatable)");
  app.add_option("--emit", o.emit,
                 "do not run: write deployment files to --out, one container per process: compose (compose.yaml,\n"
                 "scenario/, dds/, runs/, security/) or k8s (kairos.yaml: ConfigMap, Secret, Discovery Server, Pods)")
      ->check(CLI::IsMember({"compose", "k8s"}));
  app.add_option("--image", o.image, "container image for --emit (built from deploy/docker/Dockerfile)")->capture_default_str();
  add_host_options(app);
  app.add_flag("--secure", o.secure,
               "DDS-Security on (as if the scenario said security: enabled): every process authenticates with its own\n"
               "certificate, may read and write only what the graph gives its role, and all traffic is encrypted")
      ->group("Security");
  app.add_option("--security", o.security_dir,
                 "artifacts directory to use (from --make-security); default: new ones made in <run-dir>/security")
      ->group("Security");
  app.add_option("--make-security", o.make_security,
                 "do not run: make the CAs, identities, governance and permissions of the scenario in DIR and exit\n"
                 "(an existing CA in DIR is kept, so running it again renews identities and documents)")
      ->group("Security");
  app.add_option("--startup-attempts", o.startup_attempts,
                 "secure runs: start every process again when they did not all match within --startup-timeout\n"
                 "(Fast DDS 2.9 sometimes leaves two secure participants unmatched; docs/security.md)")
      ->check(CLI::Range(1, 10))->capture_default_str()->group("Security");
  app.add_option("--valid-days", o.valid_days, "validity of made certificates and permissions")
      ->check(CLI::Range(1, 3650))->capture_default_str()->group("Security");
  add_realtime_priority_option(app, o);
  auto* rec = app.add_flag("--record", o.record,
               "record every sample on the bus beside the telemetry, into <run-dir>/bus.sqlite: kairos-record starts\n"
               "before the other processes and ends after them; summary.json's \"recording\" says what it holds and\n"
               "whether a link accepted a step it lacks. Read it with kairos-echo --from FILE (docs/interop.md)")
      ->group("Recording");
  app.add_option("--record-topics", o.record_topics,
                 "with --record: only these topics (shell patterns, comma-separated, e.g. 'kairos/agent/*/cmd')")
      ->delimiter(',')->needs(rec)->group("Recording");
  app.add_flag("--quiet,-q", o.quiet, "print only the results");
}

void resolve_realtime_priority(LaunchOptions& o) {
  const std::string why = resolve_realtime_priority(o, dds::realtime_priority_refused);
  if (!why.empty())
    std::fprintf(stderr,
                 "kairos-launch: warning: real time under normal scheduling: %s. With SCHED_FIFO the command latency p99 "
                 "was a third lower (docs/benchmarks.md); --realtime-priority 0 chooses normal scheduling without this "
                 "warning.\n",
                 why.c_str());
}

std::string invalid_combination(const LaunchOptions& o, bool is_root) {
  if (o.out.empty() && o.make_security.empty()) return "--out is required";
  if (o.isolation == "netns" && o.transport == "shm")
    return "--isolation netns needs UDP: shared memory does not cross network namespaces";
  if (!o.partitions.empty() && o.isolation != "netns") return "--partition needs --isolation netns";
  if (o.isolation == "netns" && !is_root) return "--isolation netns needs root (it creates network namespaces)";
  if (o.record && !o.emit.empty())
    return "--record with --emit: deployment files hold no recorder; start kairos-record beside the deployment";
  return "";
}

}  // namespace kairos::tools
