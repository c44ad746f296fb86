#include "kairos/security/artifacts.hpp"

#include <fcntl.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <sstream>

extern char** environ;

namespace kairos::security {
namespace fs = std::filesystem;

std::string agent_identity(int follower) { return "agent-" + std::to_string(follower); }
std::string certificate_subject(const std::string& identity) { return "/C=XX/O=Kairos/CN=" + identity; }
std::string permissions_subject(const std::string& identity) { return "CN=" + identity + ",O=Kairos,C=XX"; }

std::vector<Grant> grants_for(const Scenario& s) {
  // Topic names as kairos/dds/topics.hpp spells them (this library has no DDS in it).
  auto state = [](int i) { return "kairos/plant/state/" + std::to_string(i); };
  auto agent = [](int i, const char* what) { return "kairos/agent/" + std::to_string(i) + "/" + what; };
  auto attack = [](int i) { return "kairos/attack/" + std::to_string(i); };
  const std::string leader = "kairos/leader/state", clock = "kairos/clock";
  const int N = s.followers_count();

  std::vector<Grant> g;
  Grant plant{"plant", {clock}, {leader}};
  for (int i = 1; i <= N; ++i) {
    plant.publish.push_back(state(i));
    plant.subscribe.push_back(agent(i, "cmd"));
    plant.subscribe.push_back(agent(i, "report"));
    plant.subscribe.push_back(attack(i));
  }
  g.push_back(plant);
  g.push_back({"leader", {leader}, {clock}});
  for (int i = 1; i <= N; ++i) {
    Grant a{agent_identity(i), {agent(i, "cmd"), agent(i, "status"), agent(i, "report")}, {state(i)}};
    for (int j : s.graph.neighbours(i - 1)) a.subscribe.push_back(agent(j + 1, "status"));  // a_ij > 0
    if (s.graph.b(i - 1) > 0) a.subscribe.push_back(leader);                               // b_i > 0
    g.push_back(a);
  }
  Grant attacker{"attacker", {}, {clock}};
  for (int i = 1; i <= N; ++i) attacker.publish.push_back(attack(i));
  g.push_back(attacker);
  g.push_back({"observer", {}, {"kairos/*"}});
  return g;
}

std::string iso_utc(std::chrono::system_clock::time_point t) {
  const std::time_t tt = std::chrono::system_clock::to_time_t(t);
  std::tm tm{};
  gmtime_r(&tt, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%S", &tm);
  return buf;
}

namespace {
const char* kHeader = "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n";
std::string domains(const std::string& indent) {
  return indent + "<domains><id_range><min>" + std::to_string(kDomainMin) + "</min><max>" + std::to_string(kDomainMax) +
         "</max></id_range></domains>\n";
}
std::string rule(const char* tag, const std::vector<std::string>& topics) {
  std::string x = std::string("        <") + tag + ">\n          <topics>\n";
  for (const auto& t : topics) x += "            <topic>" + t + "</topic>\n";
  x += "          </topics>\n          <partitions><partition>" + std::string(kPartitionPattern) +
       "</partition></partitions>\n        </" + tag + ">\n";
  return x;
}
}  // namespace

std::string governance_xml() {
  std::string x = kHeader;
  x +=
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd\">\n"
      "  <domain_access_rules>\n    <domain_rule>\n";
  x += domains("      ");
  x +=
      "      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>\n"
      "      <enable_join_access_control>true</enable_join_access_control>\n"
      "      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>\n"
      "      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>\n"
      "      <rtps_protection_kind>SIGN</rtps_protection_kind>\n"
      "      <topic_access_rules>\n        <topic_rule>\n"
      "          <topic_expression>*</topic_expression>\n"
      "          <enable_discovery_protection>true</enable_discovery_protection>\n"
      "          <enable_liveliness_protection>true</enable_liveliness_protection>\n"
      "          <enable_read_access_control>true</enable_read_access_control>\n"
      "          <enable_write_access_control>true</enable_write_access_control>\n"
      "          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>\n"
      "          <data_protection_kind>ENCRYPT</data_protection_kind>\n"
      "        </topic_rule>\n      </topic_access_rules>\n"
      "    </domain_rule>\n  </domain_access_rules>\n</dds>\n";
  return x;
}

std::string permissions_xml(const Grant& grant, std::chrono::system_clock::time_point not_before,
                            std::chrono::system_clock::time_point not_after) {
  std::string x = kHeader;
  x +=
      "<dds xmlns:xsi=\"http://www.w3.org/2001/XMLSchema-instance\" "
      "xsi:noNamespaceSchemaLocation=\"http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd\">\n"
      "  <permissions>\n    <grant name=\"" + grant.identity + "\">\n"
      "      <subject_name>" + permissions_subject(grant.identity) + "</subject_name>\n"
      "      <validity><not_before>" + iso_utc(not_before) + "</not_before><not_after>" + iso_utc(not_after) +
      "</not_after></validity>\n"
      "      <allow_rule>\n";
  x += domains("        ");
  if (!grant.publish.empty()) x += rule("publish", grant.publish);
  if (!grant.subscribe.empty()) x += rule("subscribe", grant.subscribe);
  x += "      </allow_rule>\n      <default>DENY</default>\n    </grant>\n  </permissions>\n</dds>\n";
  return x;
}

IdentityFiles identity_files(const std::string& dir, const std::string& identity) {
  const fs::path d = fs::absolute(dir);  // Fast DDS takes file:// URIs
  return {identity,
          (d / "identity_ca.pem").string(),
          (d / identity / "cert.pem").string(),
          (d / identity / "key.pem").string(),
          (d / "permissions_ca.pem").string(),
          (d / "governance.p7s").string(),
          (d / identity / "permissions.p7s").string()};
}

namespace {

// Runs argv (no shell) and throws with openssl's own words when it fails.
void run(const std::vector<std::string>& argv, const std::string& what, const std::string& file) {
  char log_name[] = "/tmp/kairos-openssl-XXXXXX";
  const int fd = mkstemp(log_name);
  if (fd < 0) throw SecurityError(file, "cannot create a temporary file for openssl's output");
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, fd, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&fa, fd, STDERR_FILENO);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawnp(&pid, args[0], &fa, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  int status = 0;
  if (rc == 0) waitpid(pid, &status, 0);
  std::ifstream in(log_name);
  std::stringstream out;
  out << in.rdbuf();
  close(fd);
  unlink(log_name);
  if (rc != 0) throw SecurityError(file, what + ": cannot run " + argv[0] + ": " + std::strerror(rc) + " (install openssl)");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string said = out.str();
    while (!said.empty() && (said.back() == '\n' || said.back() == ' ')) said.pop_back();
    throw SecurityError(file, what + " failed (" + argv[0] + " exit " +
                                  std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + "): " + said);
  }
}

void write_file(const fs::path& p, const std::string& text) {
  const fs::path tmp = p.string() + ".tmp";
  {
    std::ofstream out(tmp);
    out << text;
    if (!out) throw SecurityError(p.string(), "cannot write");
  }
  fs::rename(tmp, p);
}

}  // namespace

std::vector<std::string> make_artifacts(const Scenario& scenario, const std::string& dir, const MakeOptions& o) {
  if (o.valid_days < 1) throw SecurityError(dir, "valid_days must be at least 1, got " + std::to_string(o.valid_days));
  const fs::path d(dir);
  std::error_code ec;
  fs::create_directories(d / "ca", ec);
  if (ec) throw SecurityError(dir, "cannot create the directory: " + ec.message());
  fs::permissions(d / "ca", fs::perms::owner_all, fs::perm_options::replace, ec);
  const std::string days = std::to_string(o.valid_days);
  std::vector<std::string> written;
  const std::string& ssl = o.openssl;

  // The two CAs (reused when present, so that identities can be added later).
  for (const std::string ca : {"identity_ca", "permissions_ca"}) {
    const auto key = d / "ca" / (ca + ".key"), cert = d / (ca + ".pem");
    if (fs::exists(key) && fs::exists(cert)) continue;
    run({ssl, "ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", key.string()}, "creating the " + ca + " key", key.string());
    fs::permissions(key, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::replace, ec);
    const std::string cn = ca == "identity_ca" ? "Kairos Identity CA" : "Kairos Permissions CA";
    run({ssl, "req", "-new", "-x509", "-sha256", "-key", key.string(), "-out", cert.string(), "-days", days, "-subj",
         "/C=XX/O=Kairos/CN=" + cn},
        "creating the " + ca + " certificate", cert.string());
    written.push_back(cert.string());
  }
  const std::string id_ca = (d / "identity_ca.pem").string(), id_key = (d / "ca" / "identity_ca.key").string();
  const std::string perm_ca = (d / "permissions_ca.pem").string(), perm_key = (d / "ca" / "permissions_ca.key").string();
  auto sign = [&](const fs::path& xml, const fs::path& p7s) {
    run({ssl, "smime", "-sign", "-text", "-in", xml.string(), "-out", p7s.string(), "-signer", perm_ca, "-inkey", perm_key},
        "signing " + xml.filename().string() + " with the permissions CA", p7s.string());
    written.push_back(p7s.string());
  };

  write_file(d / "governance.xml", governance_xml());
  sign(d / "governance.xml", d / "governance.p7s");

  auto grants = grants_for(scenario);
  for (const auto& extra : o.extra_identities) {
    if (extra.empty() || extra.find_first_not_of("abcdefghijklmnopqrstuvwxyz0123456789-_") != std::string::npos)
      throw SecurityError(dir, "identity name '" + extra + "': use lower-case letters, digits, - and _");
    if (std::any_of(grants.begin(), grants.end(), [&](const Grant& g) { return g.identity == extra; }))
      throw SecurityError(dir, "identity '" + extra + "' exists already");
    grants.push_back({extra, {}, {"kairos/*"}});
  }
  const auto now = std::chrono::system_clock::now();
  const auto not_before = now - std::chrono::hours(1);
  const auto not_after = now + std::chrono::hours(24) * o.valid_days;
  for (const auto& g : grants) {
    const auto f = identity_files(dir, g.identity);
    fs::create_directories(d / g.identity, ec);
    if (ec) throw SecurityError((d / g.identity).string(), "cannot create the directory: " + ec.message());
    const auto csr = d / g.identity / "cert.csr";
    run({ssl, "ecparam", "-name", "prime256v1", "-genkey", "-noout", "-out", f.private_key}, "creating the key of " + g.identity, f.private_key);
    fs::permissions(f.private_key, fs::perms::owner_read | fs::perms::owner_write, fs::perm_options::replace, ec);
    run({ssl, "req", "-new", "-sha256", "-key", f.private_key, "-out", csr.string(), "-subj", certificate_subject(g.identity)},
        "creating the certificate request of " + g.identity, csr.string());
    run({ssl, "x509", "-req", "-sha256", "-in", csr.string(), "-CA", id_ca, "-CAkey", id_key, "-days", days, "-out", f.certificate},
        "issuing the certificate of " + g.identity, f.certificate);
    fs::remove(csr, ec);
    const auto xml = d / g.identity / "permissions.xml";
    write_file(xml, permissions_xml(g, not_before, not_after));
    sign(xml, f.permissions);
    written.push_back(f.certificate);
    written.push_back(f.private_key);
  }
  return written;
}

}  // namespace kairos::security
