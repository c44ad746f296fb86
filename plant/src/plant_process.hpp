#pragma once
// The kairos-plant process: the followers' true dynamics and the run's clock
// on the bus (plant_process.cpp says how a step goes in each mode).
#include "kairos/dds/process.hpp"
#include "kairos/scenario.hpp"

namespace kairos::dds {

/// Runs the plant to the end of the run and writes telemetry.csv and
/// summary.json to o.run_dir; returns the exit code. `clock_readers`: readers
/// of kairos/clock besides the leader and the attacker that the start waits
/// for (kairos-launch's recorder and clock observer; the recorder subscribes
/// the clock only once it hears every writer of the run).
int run_plant(const ProcessOptions& o, const Scenario& s, int clock_readers = 0);

}  // namespace kairos::dds
