// libFuzzer target: bytes off the wire. The first byte picks a message type;
// the rest is deserialised by the generated CDR code, checked by the Kairos
// validators and, for status samples, pushed through a faulted link. A
// deserialised message may be refused; nothing may crash, and no sample that
// failed its check may ever be accepted.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <stdexcept>

#include "kairos.h"
#include "kairosPubSubTypes.h"
#include "kairos/dds/link.hpp"
#include "kairos/dds/messages.hpp"
#include "kairos/scenario.hpp"

namespace {
const kairos::Scenario& scenario() {
  static const kairos::Scenario s = kairos::load_scenario(KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml",
                                                          {{"faults.events", "[{kind: duplicate, topic: status, start: 0.01, duration: 10},"
                                                                             " {kind: corrupt, topic: status, start: 1, duration: 1, value: inf}]"}});
  return s;
}

template <class T, class P>
bool read(const std::uint8_t* data, std::size_t size, T& out) {
  if (size > 1 << 16) return false;
  eprosima::fastrtps::rtps::SerializedPayload_t payload(static_cast<std::uint32_t>(size));
  std::memcpy(payload.data, data, size);
  payload.length = static_cast<std::uint32_t>(size);
  P type;
  try {
    return type.deserialize(&payload, &out);
  } catch (...) {
    return false;
  }
}

void require(bool ok, const char* what) {
  if (!ok) throw std::logic_error(what);  // an uncaught exception aborts: libFuzzer reports it
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  using namespace kairos;
  using namespace kairos::dds;
  const Scenario& s = scenario();
  const std::uint8_t kind = data[0] % 5;
  ++data, --size;
  switch (kind) {
    case 0: {
      msg::Status m;
      if (!read<msg::Status, msg::StatusPubSubType>(data, size, m)) return 0;
      const std::string why = check_status(m, s, 1, 2);
      LinkReceiver<msg::Status> rx("status/2", LinkModel(s.faults, BusTopic::Status, 2, 1, s.time.dt),
                                   [&s](const msg::Status& x) { return check_status(x, s, 1, 2); }, s);
      rx.offer(m, 7);
      const long k = m.stamp().step();
      if (k >= 0 && k <= s.time.steps()) rx.resolve(k);
      if (rx.latest()) {
        require(why.empty(), "a refused status was accepted");
        for (double v : rx.latest()->shifted_state()) require(std::isfinite(v), "a non-finite status was accepted");
      }
      break;
    }
    case 1: {
      msg::Command m;
      if (read<msg::Command, msg::CommandPubSubType>(data, size, m) && check_command(m, s, 1, 1).empty())
        for (std::size_t l = 0; l < m.u().size(); ++l) require(std::abs(m.u()[l]) < 40.0, "an out-of-range command passed");
      break;
    }
    case 2: {
      msg::State m;
      if (read<msg::State, msg::StatePubSubType>(data, size, m)) (void)check_state(m, s, 1, 3);
      break;
    }
    case 3: {
      msg::LeaderState m;
      if (read<msg::LeaderState, msg::LeaderStatePubSubType>(data, size, m)) (void)check_leader(m, s, 1);
      break;
    }
    default: {
      msg::Attack m;
      if (read<msg::Attack, msg::AttackPubSubType>(data, size, m)) (void)check_attack(m, s, 1, 4);
      break;
    }
  }
  return 0;
}
