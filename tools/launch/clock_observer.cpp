#include "clock_observer.hpp"

#include <fcntl.h>
#include <sched.h>
#include <unistd.h>

#include <stdexcept>

#include "../netns.hpp"
#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/topics.hpp"

namespace kairos::tools {

struct ClockObserver::Reader {
  std::unique_ptr<dds::Reader<msg::Clock>> reader;
};

namespace {
std::unique_ptr<dds::Participant> in_switch_namespace(const dds::ParticipantOptions& options, const NetnsFabric& fabric) {
  const int home = open("/proc/self/ns/net", O_RDONLY | O_CLOEXEC);
  if (home < 0 || !fabric.enter(-1)) {
    if (home >= 0) close(home);
    throw std::runtime_error("cannot enter the switch namespace for the clock observer");
  }
  std::unique_ptr<dds::Participant> p;
  try {
    p = std::make_unique<dds::Participant>(options);
  } catch (...) {
    setns(home, CLONE_NEWNET);
    close(home);
    throw;
  }
  setns(home, CLONE_NEWNET);
  close(home);
  return p;
}
}  // namespace

ClockObserver::ClockObserver(const dds::ParticipantOptions& options, const NetnsFabric* fabric, unsigned long long run_id)
    : participant_(fabric ? in_switch_namespace(options, *fabric) : std::make_unique<dds::Participant>(options)),
      clock_(std::make_unique<Reader>()), run_id_(run_id) {
  clock_->reader = participant_->reader<msg::Clock, msg::ClockPubSubType>(dds::topics::clock(), dds::TopicKind::Observe);
}

ClockObserver::~ClockObserver() = default;

long ClockObserver::newest_step() {
  msg::Clock c;
  while (clock_->reader->take(c))
    if (c.stamp().run_id() == run_id_ && c.action() == msg::CLOCK_STEP) newest_ = std::max(newest_, static_cast<long>(c.stamp().step()));
  return newest_;
}

}  // namespace kairos::tools
