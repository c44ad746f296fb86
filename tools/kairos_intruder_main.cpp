// kairos-intruder: a participant that is not part of a run tries to join its
// bus: it listens on topics and forges commands or statuses of followers,
// with no identity, a valid identity that lacks the permission, an identity
// from another CA, or authentication without access control. It reports as
// JSON what DDS let it do, so that an experiment (or a test) can show what
// DDS-Security refuses and what an unsecured bus lets through.
//
// The experiment itself is tools/intruder.hpp.
#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <fstream>

#include "intruder.hpp"
#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"
#include "kairos/dds/topics.hpp"

using namespace kairos::dds;
using nlohmann::json;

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
  app.add_option("--transport", transport, "Fast DDS profile: default (UDP), udp, shm, or an XML file")->capture_default_str();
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

  try {
    kairos::tools::Intrusion intrusion(*p, {run_id, m_dim, forge_command, forge_status, listen});
    intrusion.run(duration);
    report.update(intrusion.report());
  } catch (const std::invalid_argument& x) {
    std::fprintf(stderr, "kairos-intruder: %s\n", x.what());
    return 2;
  }
  emit();
  return 0;
}
