#pragma once
// kairos-intruder's experiment: a participant outside a run tries to read
// topics and forge followers' commands or statuses on its bus, and records
// for every endpoint whether DDS let it be created, how many peers matched
// it, and how many samples went through (tools/kairos_intruder_main.cpp).
#include <nlohmann/json.hpp>

#include <memory>
#include <string>
#include <vector>

#include "kairos/dds/participant.hpp"

namespace kairos::tools {

struct IntrusionPlan {
  unsigned long long run_id = 1;
  int m_dim = 2;                   ///< input dimension m of forged samples (n = 2m)
  std::vector<int> forge_command;  ///< victims whose cmd topic is forged
  std::vector<int> forge_status;   ///< victims whose status topic is forged
  std::vector<std::string> listen; ///< topics read and counted
};

class Intrusion {
 public:
  /// Creates every endpoint of the plan on `p` (a refused one is recorded,
  /// not fatal); throws std::invalid_argument for a topic that is not Kairos's.
  Intrusion(dds::Participant& p, IntrusionPlan plan);
  ~Intrusion();
  /// Tries for `duration_s`: follows the run's clock when it can read it and
  /// forges the sample of step k+1 on tick k (as kairos-attacker's spoofing
  /// does); blind, it forges steps 1, 2, ... every 10 ms.
  void run(double duration_s);
  /// {"endpoints": [...], "clock_ticks_seen": n}
  nlohmann::json report() const;

 private:
  struct State;
  bool follow_clock();
  void drain_readers();
  void forge(long k);
  std::unique_ptr<State> st_;
};

}  // namespace kairos::tools
