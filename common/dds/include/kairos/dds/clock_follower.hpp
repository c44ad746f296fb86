#pragma once
// The loop of a process driven by the plant's clock (kairos-leader,
// kairos-attacker): every tick k of kairos/clock (a repeated tick again, which
// is how a lockstep step recovers a lost sample) calls on_tick(k, t_k), until
// the last step or the plant's stop. Before returning it lets `flush` wait
// until its samples are acknowledged (a reliable writer deleted early takes
// unacknowledged samples with it) and waits, bounded, for the plant's stop.
#include <functional>

#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"

namespace kairos::dds {

int follow_clock(Participant& participant, const ProcessOptions& options, long steps,
                 const std::function<void(long k, double t)>& on_tick, const std::function<void()>& flush);

}  // namespace kairos::dds
