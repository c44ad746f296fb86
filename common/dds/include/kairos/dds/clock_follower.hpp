#pragma once
// follow_clock of step_protocol.hpp on the bus, for kairos-leader and
// kairos-attacker: the ticks come from kairos/clock (this run's only), the
// waits from the participant. `flush` waits until the process's samples are
// acknowledged (a reliable writer deleted early takes unacknowledged samples
// with it). Returns the process's exit code.
#include <functional>

#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"

namespace kairos::dds {

int follow_clock(Participant& participant, const ProcessOptions& options, long steps,
                 const std::function<void(long k, double t)>& on_tick, const std::function<void()>& flush);

}  // namespace kairos::dds
