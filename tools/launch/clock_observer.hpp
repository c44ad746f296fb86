#pragma once
// The launcher's view of the run's clock: an observer participant on
// kairos/clock (best effort, it never slows the run). Process faults and
// partitions happen at run time, not wall time.
#include <memory>

#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"

namespace kairos::tools {

class NetnsFabric;

class ClockObserver {
 public:
  /// In namespace mode (`fabric`) the participant is created inside the
  /// switch namespace, so that its sockets live on the bridge.
  ClockObserver(const dds::ParticipantOptions& options, const NetnsFabric* fabric, unsigned long long run_id);
  ~ClockObserver();
  /// The newest step of this run the plant announced so far (-1: none yet).
  long newest_step();

 private:
  std::unique_ptr<dds::Participant> participant_;
  struct Reader;
  std::unique_ptr<Reader> clock_;
  unsigned long long run_id_;
  long newest_ = -1;
};

}  // namespace kairos::tools
