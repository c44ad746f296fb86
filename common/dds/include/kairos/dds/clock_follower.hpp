#pragma once
// follow_clock of step_protocol.hpp on the bus, for kairos-leader and
// kairos-attacker: the ticks come from kairos/clock (this run's only), the
// waits from the participant. `flush` waits until the process's samples are
// acknowledged (a reliable writer deleted early takes unacknowledged samples
// with it). Returns the process's exit code.
#include <functional>
#include <string>
#include <vector>

#include "kairos/dds/participant.hpp"
#include "kairos/dds/process.hpp"

namespace kairos::dds {

/// The start-up barrier before the clock reader appears: the process's own
/// writers matched to every reader they must reach (`missing` lists those
/// not yet matched, by name), within --startup-timeout (PeerTimeout naming
/// them). A secure start-up renews the participant while they are not
/// (await_peers_renewing; run_renewing_participant catches the renewal).
/// No barrier when `missing` is not set.
struct RenewingStartup {
  std::string who;                                    ///< "kairos-leader"
  std::function<std::vector<std::string>()> missing;  ///< its writers' readers not yet matched, named
  Clock::time_point started{};                        ///< when the first participant was created
  int renewals = 0;                                   ///< participants before this one
  int rank = 1;                                       ///< renewal_stagger_s's rank (leader 1, attacker 2)
};

int follow_clock(Participant& participant, const ProcessOptions& options, long steps,
                 const std::function<void(long k, double t)>& on_tick, const std::function<void()>& flush,
                 const RenewingStartup& startup = {});

}  // namespace kairos::dds
