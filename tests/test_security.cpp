// DDS-Security artifacts: grants derived from the graph (oracle: the graph's
// adjacency and pinning), the documents, and the pre-flight checks a
// process runs (every way a file can be bad gets its own message). The
// artifacts are made with the real openssl CLI in a scratch directory.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "kairos/scenario.hpp"
#include "kairos/security/artifacts.hpp"

namespace fs = std::filesystem;
using namespace kairos;
using namespace kairos::security;

namespace {

Scenario scenario(const std::string& name) { return load_scenario(std::string(KAIROS_SOURCE_DIR) + "/deploy/scenarios/" + name); }

std::set<std::string> as_set(const std::vector<std::string>& v) { return {v.begin(), v.end()}; }

const Grant& grant(const std::vector<Grant>& g, const std::string& id) {
  const auto it = std::find_if(g.begin(), g.end(), [&](const Grant& x) { return x.identity == id; });
  if (it == g.end()) throw std::runtime_error("no grant " + id);
  return *it;
}

std::string read(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}
void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }

// Artifacts made once for the suite (openssl takes ~0.5 s).
class Artifacts : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    root_ = fs::temp_directory_path() / ("kairos-security-test-" + std::to_string(getpid()));
    fs::remove_all(root_);
    make_artifacts(scenario("paper-baseline.yaml"), (root_ / "a").string());
    make_artifacts(scenario("paper-baseline.yaml"), (root_ / "b").string());  // another CA
  }
  static void TearDownTestSuite() { fs::remove_all(root_); }
  // A private copy of run A's artifacts to break.
  fs::path copy(const std::string& tag) {
    const auto d = root_ / tag;
    fs::remove_all(d);
    fs::copy(root_ / "a", d, fs::copy_options::recursive);
    return d;
  }
  static fs::path root_;
};
fs::path Artifacts::root_;

std::string error_of(const IdentityFiles& f, std::chrono::system_clock::time_point now = std::chrono::system_clock::now()) {
  try {
    check_identity(f, now);
  } catch (const SecurityError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(SecurityGrants, AgentsMayWriteOnlyTheirOwnTopicsAndReadWhatTheGraphGives) {
  for (const std::string name : {"paper.yaml", "directed-ring5.yaml"}) {
    const auto s = scenario(name);
    const auto g = grants_for(s);
    const int N = s.followers_count();
    ASSERT_EQ(g.size(), static_cast<std::size_t>(N + 4)) << name;
    for (int i = 1; i <= N; ++i) {
      const auto& a = grant(g, agent_identity(i));
      const std::string own = "kairos/agent/" + std::to_string(i) + "/";
      EXPECT_EQ(as_set(a.publish), (std::set<std::string>{own + "cmd", own + "status", own + "report"})) << name << " agent " << i;
      std::set<std::string> reads{"kairos/plant/state/" + std::to_string(i)};
      for (int j = 0; j < N; ++j)
        if (s.graph.a(i - 1, j) > 0) reads.insert("kairos/agent/" + std::to_string(j + 1) + "/status");
      if (s.graph.b(i - 1) > 0) reads.insert("kairos/leader/state");
      EXPECT_EQ(as_set(a.subscribe), reads) << name << " agent " << i;
    }
    // Nobody but agent i writes agent i's topics; only the plant writes states.
    for (const auto& x : g)
      for (const auto& t : x.publish) {
        if (t.rfind("kairos/agent/", 0) == 0) {
          EXPECT_EQ(x.identity, "agent-" + t.substr(13, t.find('/', 13) - 13)) << t;
        }
        if (t.rfind("kairos/plant/", 0) == 0 || t == "kairos/clock") {
          EXPECT_EQ(x.identity, "plant") << t;
        }
      }
    const auto& attacker = grant(g, "attacker");
    EXPECT_EQ(attacker.publish.size(), static_cast<std::size_t>(N));
    for (const auto& t : attacker.publish) EXPECT_EQ(t.rfind("kairos/attack/", 0), 0u) << t;
    EXPECT_EQ(as_set(attacker.subscribe), std::set<std::string>{"kairos/clock"});
    EXPECT_TRUE(grant(g, "observer").publish.empty());
    const auto& plant = grant(g, "plant");
    EXPECT_EQ(plant.publish.size(), static_cast<std::size_t>(N + 1));
    EXPECT_EQ(plant.subscribe.size(), static_cast<std::size_t>(3 * N + 1));
  }
}

TEST(SecurityDocuments, PermissionsCarryTheSubjectValidityAndDefaultDeny) {
  const Grant g{"agent-3", {"kairos/agent/3/cmd"}, {"kairos/plant/state/3"}};
  const auto t0 = std::chrono::system_clock::from_time_t(0);
  EXPECT_EQ(iso_utc(t0), "1970-01-01T00:00:00");
  const auto x = permissions_xml(g, t0, t0 + std::chrono::hours(24 * 365));
  EXPECT_NE(x.find("<subject_name>CN=agent-3,O=Kairos,C=XX</subject_name>"), std::string::npos);
  EXPECT_NE(x.find("<not_before>1970-01-01T00:00:00</not_before><not_after>1971-01-01T00:00:00</not_after>"), std::string::npos);
  EXPECT_NE(x.find("<publish>\n          <topics>\n            <topic>kairos/agent/3/cmd</topic>"), std::string::npos);
  EXPECT_NE(x.find("<default>DENY</default>"), std::string::npos);
  EXPECT_EQ(certificate_subject("agent-3"), "/C=XX/O=Kairos/CN=agent-3");
  const auto gov = governance_xml();
  for (const char* need : {"<allow_unauthenticated_participants>false<", "<enable_join_access_control>true<",
                           "<discovery_protection_kind>ENCRYPT<", "<liveliness_protection_kind>ENCRYPT<",
                           "<data_protection_kind>ENCRYPT<", "<enable_write_access_control>true<", "<enable_read_access_control>true<"})
    EXPECT_NE(gov.find(need), std::string::npos) << need;
}

TEST_F(Artifacts, EveryIdentityPassesItsChecks) {
  for (const auto& g : grants_for(scenario("paper-baseline.yaml"))) {
    const auto f = identity_files((root_ / "a").string(), g.identity);
    EXPECT_EQ(error_of(f), "") << g.identity;
    EXPECT_EQ(fs::status(f.private_key).permissions() & (fs::perms::group_all | fs::perms::others_all), fs::perms::none)
        << "key readable by others: " << f.private_key;
  }
  EXPECT_FALSE(fs::exists(root_ / "a" / "agent-1" / "cert.csr"));
}

TEST_F(Artifacts, AMissingFileIsNamed) {
  const auto d = copy("missing");
  fs::remove(d / "agent-2" / "key.pem");
  const auto e = error_of(identity_files(d.string(), "agent-2"));
  EXPECT_NE(e.find((d / "agent-2" / "key.pem").string() + ": missing (private key of agent-2)"), std::string::npos) << e;
  fs::remove(d / "governance.p7s");
  EXPECT_NE(error_of(identity_files(d.string(), "plant")).find("governance.p7s: missing (governance)"), std::string::npos);
}

TEST_F(Artifacts, TamperedPermissionsDoNotVerify) {
  const auto d = copy("tampered");
  const auto p = d / "agent-2" / "permissions.p7s";
  auto text = read(p);
  const auto at = text.find("<topic>kairos/agent/2/cmd</topic>");
  ASSERT_NE(at, std::string::npos);
  text.replace(at, 33, "<topic>kairos/agent/3/cmd</topic>");  // grant itself another agent's command
  write(p, text);
  const auto e = error_of(identity_files(d.string(), "agent-2"));
  EXPECT_NE(e.find(p.string() + ": signature does not verify against the permissions CA"), std::string::npos) << e;
  write(p, "not S/MIME at all\n");
  EXPECT_NE(error_of(identity_files(d.string(), "agent-2")).find("not an S/MIME signed document"), std::string::npos);
}

TEST_F(Artifacts, AnotherIdentitysPermissionsHaveNoGrantForThisSubject) {
  const auto d = copy("swapped");
  fs::copy_file(d / "agent-1" / "permissions.p7s", d / "agent-2" / "permissions.p7s", fs::copy_options::overwrite_existing);
  const auto e = error_of(identity_files(d.string(), "agent-2"));
  EXPECT_NE(e.find("no grant for the certificate's subject CN=agent-2,O=Kairos,C=XX"), std::string::npos) << e;
}

TEST_F(Artifacts, ACertificateOrDocumentsFromAnotherCaAreRefused) {
  const auto d = copy("foreign");
  fs::copy_file(root_ / "b" / "agent-2" / "cert.pem", d / "agent-2" / "cert.pem", fs::copy_options::overwrite_existing);
  fs::copy_file(root_ / "b" / "agent-2" / "key.pem", d / "agent-2" / "key.pem", fs::copy_options::overwrite_existing);
  auto e = error_of(identity_files(d.string(), "agent-2"));
  EXPECT_NE(e.find("cert.pem: not issued by the identity CA"), std::string::npos) << e;
  const auto d2 = copy("foreign-docs");
  fs::copy_file(root_ / "b" / "agent-2" / "permissions.p7s", d2 / "agent-2" / "permissions.p7s", fs::copy_options::overwrite_existing);
  e = error_of(identity_files(d2.string(), "agent-2"));
  EXPECT_NE(e.find("permissions.p7s: signature does not verify"), std::string::npos) << e;
}

TEST_F(Artifacts, AKeyThatIsNotTheCertificatesIsRefused) {
  const auto d = copy("wrong-key");
  fs::copy_file(d / "agent-1" / "key.pem", d / "agent-2" / "key.pem", fs::copy_options::overwrite_existing);
  const auto e = error_of(identity_files(d.string(), "agent-2"));
  EXPECT_NE(e.find("key.pem: does not match the certificate"), std::string::npos) << e;
}

TEST_F(Artifacts, ExpiredAndNotYetValidAreRefused) {
  const auto f = identity_files((root_ / "a").string(), "agent-1");
  const auto now = std::chrono::system_clock::now();
  EXPECT_NE(error_of(f, now + std::chrono::hours(24 * 31)).find("certificate expired on"), std::string::npos);
  EXPECT_NE(error_of(f, now - std::chrono::hours(2)).find("certificate not valid before"), std::string::npos);
  // A grant past its validity, correctly signed: the permissions document itself is refused.
  const auto d = copy("expired-grant");
  auto xml = read(d / "agent-1" / "permissions.xml");
  const auto a = xml.find("<not_after>"), b = xml.find("</not_after>");
  xml.replace(a + 11, b - a - 11, iso_utc(now - std::chrono::minutes(5)));
  write(d / "agent-1" / "permissions.xml", xml);
  const std::string cmd = "openssl smime -sign -text -in " + (d / "agent-1" / "permissions.xml").string() + " -out " +
                          (d / "agent-1" / "permissions.p7s").string() + " -signer " + (d / "permissions_ca.pem").string() +
                          " -inkey " + (d / "ca" / "permissions_ca.key").string();
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const auto e = error_of(identity_files(d.string(), "agent-1"));
  EXPECT_NE(e.find("the grant for CN=agent-1,O=Kairos,C=XX expired on"), std::string::npos) << e;
}

TEST_F(Artifacts, MakingAgainKeepsTheCaAndAddsIdentities) {
  const auto d = copy("again");
  const auto ca = read(d / "identity_ca.pem");
  MakeOptions o;
  o.extra_identities = {"recorder-2"};
  make_artifacts(scenario("paper-baseline.yaml"), d.string(), o);
  EXPECT_EQ(read(d / "identity_ca.pem"), ca);
  EXPECT_EQ(error_of(identity_files(d.string(), "recorder-2")), "");
  EXPECT_EQ(error_of(identity_files(d.string(), "agent-1")), "");
  o.extra_identities = {"Bad Name"};
  EXPECT_THROW(make_artifacts(scenario("paper-baseline.yaml"), d.string(), o), SecurityError);
  MakeOptions no_openssl;
  no_openssl.openssl = "/nonexistent/openssl";
  try {
    make_artifacts(scenario("paper-baseline.yaml"), (root_ / "no-openssl").string(), no_openssl);
    FAIL() << "expected a SecurityError";
  } catch (const SecurityError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot run /nonexistent/openssl"), std::string::npos) << e.what();
  }
}

TEST(SecurityScenario, TheScenarioSwitchIsValidated) {
  const auto base = std::string(KAIROS_SOURCE_DIR) + "/deploy/scenarios/paper-baseline.yaml";
  EXPECT_FALSE(load_scenario(base).security);
  EXPECT_TRUE(load_scenario(base, {parse_override("security=enabled")}).security);
  try {
    load_scenario(base, {parse_override("security=yes")});
    FAIL() << "expected a ScenarioError";
  } catch (const ScenarioError& e) {
    EXPECT_NE(std::string(e.what()).find("security (from --set security=yes): expected one of enabled, disabled, got 'yes'"), std::string::npos) << e.what();
  }
}
