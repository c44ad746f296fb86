#pragma once
// DDS-Security artifacts for a scenario (DESIGN.md §8, docs/security.md).
//
// From the communication graph a scenario defines, this derives one identity
// per process and what each identity may publish and subscribe to:
//
//   plant      publishes  kairos/plant/state/<i> (every i), kairos/clock
//              subscribes kairos/agent/<i>/cmd, kairos/agent/<i>/report,
//                         kairos/attack/<i>, kairos/leader/state
//   leader     publishes  kairos/leader/state;   subscribes kairos/clock
//   agent-<i>  publishes  its own cmd, status and report;
//              subscribes its own state, the status of each j with a_ij > 0
//              and, when b_i > 0, the leader
//   attacker   publishes  kairos/attack/<i> only (the physically modelled
//              actuator channel); subscribes kairos/clock
//   observer   subscribes every kairos/ topic, publishes nothing (the
//              launcher's clock observer, kairos-echo, recorders)
//
// and writes, with the openssl command-line tool, an identity CA and a
// permissions CA (EC prime256v1, ECDSA-SHA256), a certificate and key per
// identity, the governance document and one permissions document per
// identity, both S/MIME-signed by the permissions CA. Nothing here touches DDS.
#include <chrono>
#include <stdexcept>
#include <string>
#include <vector>

#include "kairos/scenario.hpp"

namespace kairos::security {

/// A security artifact is missing, malformed, expired, tampered with, or
/// could not be made: what() names the file and says why.
class SecurityError : public std::runtime_error {
 public:
  SecurityError(const std::string& file, const std::string& why) : std::runtime_error(file + ": " + why), file_(file) {}
  const std::string& file() const { return file_; }

 private:
  std::string file_;
};

/// What one identity may do on the bus: topic names, exact.
struct Grant {
  std::string identity;  ///< plant, leader, agent-<i>, attacker, observer
  std::vector<std::string> publish;
  std::vector<std::string> subscribe;
};

/// The grants of every process of `scenario`, derived from its graph, in
/// the order plant, leader, agent-1..N, attacker, observer. The attacker's
/// grant exists whether or not the scenario has attacks.
std::vector<Grant> grants_for(const Scenario& scenario);

/// The identity a process runs as: "plant", "leader", "agent-<i>",
/// "attacker", "observer".
std::string agent_identity(int follower);

/// X.509 subject of an identity's certificate, as openssl -subj writes it.
std::string certificate_subject(const std::string& identity);  ///< "/C=XX/O=Kairos/CN=<identity>"
/// The same name as a permissions document's <subject_name> (RFC 4514
/// order: most specific first, which is how Fast DDS compares it).
std::string permissions_subject(const std::string& identity);  ///< "CN=<identity>,O=Kairos,C=XX"

/// Every DDS partition of a Kairos run: kairos.<run id>, and kairos.* for observers.
inline constexpr const char* kPartitionPattern = "kairos.*";
/// The domains the documents cover (every domain kairos accepts).
inline constexpr int kDomainMin = 0, kDomainMax = 232;

/// Governance: authentication required, unauthenticated participants not
/// allowed, join access control on, discovery, liveliness and topic data
/// and metadata encrypted, RTPS messages signed, for every kairos topic.
std::string governance_xml();

/// A permissions document with one grant, valid on [not_before, not_after)
/// (UTC), default DENY.
std::string permissions_xml(const Grant& grant, std::chrono::system_clock::time_point not_before,
                            std::chrono::system_clock::time_point not_after);

/// ISO 8601 UTC, the form permissions documents use: 2026-12-12T10:57:00.
std::string iso_utc(std::chrono::system_clock::time_point t);

/// The files a process loads (Fast DDS's dds.sec.* properties), under one
/// artifacts directory DIR:
///   DIR/identity_ca.pem, DIR/permissions_ca.pem, DIR/governance.p7s,
///   DIR/<identity>/cert.pem, key.pem, permissions.p7s
/// (the CA keys are in DIR/ca/, which a process never needs).
struct IdentityFiles {
  std::string identity;
  std::string identity_ca, certificate, private_key;
  std::string permissions_ca, governance, permissions;
};
IdentityFiles identity_files(const std::string& dir, const std::string& identity);

struct MakeOptions {
  int valid_days = 30;              ///< certificates and permissions, from one hour before now
  std::string openssl = "openssl";  ///< the openssl executable
  std::vector<std::string> extra_identities;  ///< more observer-like identities (recorders), read-only
};

/// Creates every artifact of `scenario` in `dir` (created if missing; an
/// existing CA there is reused, so identities can be added later). Returns
/// the files written. Throws SecurityError naming the step that failed and
/// what openssl said.
std::vector<std::string> make_artifacts(const Scenario& scenario, const std::string& dir, const MakeOptions& options = {});

/// The checks a process runs before it hands its files to Fast DDS (whose
/// own message for every one of these is "initialization error"):
/// every file present and readable; the certificate parses, is within its
/// validity and was issued by the identity CA; the key is a private key that
/// matches the certificate; governance and permissions are S/MIME documents
/// whose signature verifies against the permissions CA (tampering breaks
/// it); the permissions hold a grant for the certificate's subject that is
/// within its validity. Throws SecurityError with the file and the reason.
void check_identity(const IdentityFiles& files, std::chrono::system_clock::time_point now = std::chrono::system_clock::now());

}  // namespace kairos::security
