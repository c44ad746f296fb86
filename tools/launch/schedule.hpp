#pragma once
// What the launcher does to the run's processes and when, by run time (the
// plant's clock): the scenario's process faults (kill, restart after) and the
// --partition cuts of namespace mode. Pure bookkeeping, no processes here:
// `due(step)` says what is due at the run's step and records it once.
#include <nlohmann/json.hpp>

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "kairos/faults.hpp"

namespace kairos::tools {

/// --partition NAME:FROM:TO: a process cut off the network on [FROM, TO) s.
struct Partition {
  std::string name;
  double from = 0, to = 0;
};
/// Parses NAME:FROM:TO; throws std::invalid_argument saying what is wrong.
Partition parse_partition(const std::string& text);

struct ScheduledAction {
  enum class Kind { Kill, Restart, CutOff, Reconnect } kind;
  std::string process;
  int agent = 0;  ///< Kill of an agent: its id (its checkpoint is kept as it was at the kill)
};

class ProcessSchedule {
 public:
  ProcessSchedule(const std::vector<ProcessFault>& faults, std::vector<Partition> partitions, double dt);

  /// The actions due at run step `step` (never before step 0), each once.
  /// `dead(name)`: the process is not running. A kill is due at `at` of a
  /// running process; a restart once its kill happened, `step` reached
  /// at + restart_after and the process is gone.
  std::vector<ScheduledAction> due(long step, const std::function<bool(const std::string&)>& dead);

  bool empty() const { return faults_.empty() && partitions_.empty(); }
  /// summary.json's process_faults entries: every scheduled kill and every partition, with the steps they happened.
  nlohmann::json events() const;

 private:
  struct Fault {
    ProcessFault fault;
    long kill_step = -1, restart_step = -1;
  };
  struct Cut {
    Partition p;
    long down_step = -1, up_step = -1;
  };
  std::vector<Fault> faults_;
  std::vector<Cut> partitions_;
  double dt_;
};

}  // namespace kairos::tools
