#pragma once
// Checks and preparations before any process of a run starts, so that a
// bad file or a bad combination is the launcher's own clear error.
#include <string>
#include <vector>

#include "kairos/scenario.hpp"
#include "options.hpp"
#include "supervisor.hpp"

namespace kairos::tools {

/// Whether the run is secure (--secure, --security DIR or the scenario's security: enabled).
bool security_on(const LaunchOptions& o, const Scenario& s);

/// DDS-Security for one run: the artifacts directory every process gets
/// (made in <run-dir>/security unless --security names one), with every
/// identity the run needs checked first (a bad file is the launcher's exit 3,
/// not a line in a process's log). "" when security is off. Throws
/// std::invalid_argument for --discovery server with security,
/// security::SecurityError for a missing, expired or tampered file.
std::string prepare_security(const LaunchOptions& o, const Scenario& s, const std::string& run_dir);

/// Every identity a run of `s` needs: plant, leader, observer (the
/// launcher's clock observer), attacker when it has attacks, agent-<i>.
std::vector<std::string> identities_needed(const Scenario& s);

/// The processes of one run with their command lines: kairos-plant,
/// kairos-leader, kairos-attacker when the scenario has attacks, and
/// kairos-agent --id i for every follower, all with the same scenario file,
/// run directory, domain, run id, scale, mode, transport, timeouts and
/// --security (`security_dir`, or off).
std::vector<Child> plan_processes(const LaunchOptions& o, const Scenario& s, const std::string& bin, const std::string& scenario_file,
                                  const std::string& dir, double scale, unsigned long long run_id, const std::string& security_dir);

/// Where --record puts a run's bus recording: <dir>/bus.sqlite.
std::string recording_path(const std::string& dir);

/// --record: puts kairos-record first (before the run's processes, which
/// start once its readers exist), recording `o.record_topics` (default:
/// every topic) of the run into recording_path(dir) with the run's domain,
/// mode, transport and, when secure, the read-only observer identity. It is
/// a service that ends by itself after the run. In lockstep, when the clock
/// is recorded, the recorder is gated (kairos-record --gate: every recorded
/// topic that will have a writer) and true is returned: the plant must then
/// wait for it with wait_for_clock_readers, so that no step is written
/// before the recorder hears every writer.
bool add_recorder(std::vector<Child>& children, const LaunchOptions& o, const Scenario& s, const std::string& bin,
                  const std::string& dir, unsigned long long run_id, const std::string& security_dir);

/// kairos-plant --clock-readers n: the start also waits for n more readers
/// of kairos/clock (the gated recorder, the launcher's clock observer).
void wait_for_clock_readers(std::vector<Child>& children, int n);

/// --discovery server: writes the client profile (the server's address and
/// a port of this run) into the run directory, points every process at it
/// and puts fast-discovery-server first. `in_netns`: the server lives in the
/// switch namespace. Returns the profile's path.
std::string add_discovery_server(std::vector<Child>& children, const std::string& dir, unsigned long long run_id, bool in_netns);

}  // namespace kairos::tools
