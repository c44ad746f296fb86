#pragma once
// kairos-launch --emit compose|k8s: the deployment files of a run, one
// container per process (DESIGN.md §9). Nothing is started: the files are
// written to a directory, with the resolved scenario and the DDS profile the
// containers use.
//
//   compose  compose.yaml: one service per process on one bridge network
//            (UDP; multicast discovery, or with discovery = server a
//            fast-discovery-server service every participant is a client
//            of); volumes for the scenario, the profiles, the run
//            directory and the security artifacts.
//   k8s      kairos.yaml: a ConfigMap (scenario, DDS profile), a Secret for
//            security artifacts, a Discovery Server Deployment and Service
//            (multicast does not cross pods), one Pod per process.
#include <string>
#include <vector>

#include "kairos/scenario.hpp"

namespace kairos::tools {

struct EmitOptions {
  std::string kind;              ///< compose | k8s
  std::string image = "kairos:latest";
  std::string discovery = "multicast";  ///< compose only; k8s always uses the server
  unsigned long long run_id = 1;
  int domain = 0;
  std::string mode = "lockstep";
  double scale = 1.0;
  /// DDS-Security (compose with multicast only): artifacts are made in
  /// DIR/security and every service gets --security /kairos/security.
  bool secure = false;
  int valid_days = 30;
};

/// The processes of a scenario, in start order: {name, argv after the executable}.
struct ProcessSpec {
  std::string name;        ///< plant, leader, attacker, agent-1, ...
  std::string executable;  ///< kairos-plant, ...
  std::vector<std::string> args;
};
std::vector<ProcessSpec> processes_of(const Scenario& s);

/// Writes the files into `dir` (created) and returns the paths written.
/// `resolved_yaml` is the scenario as it runs (scenario.resolved.yaml).
std::vector<std::string> emit_deployment(const Scenario& s, const std::string& resolved_yaml, const EmitOptions& o,
                                         const std::string& dir);

}  // namespace kairos::tools
