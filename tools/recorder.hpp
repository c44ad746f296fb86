#pragma once
// kairos-record's work: one reader per recorded topic, every sample taken as
// it arrives and committed every 20 ms into a RecordingWriter, until the run
// stops (the plant's clock said stop and its writers are gone), a duration
// ends, or SIGINT/SIGTERM. With a gate, the clock is subscribed last.
#include <string>
#include <vector>

#include "kairos/dds/participant.hpp"
#include "recording.hpp"
#include "topic_selection.hpp"

namespace kairos::tools {

struct RecorderOptions {
  unsigned long long run_id = 0;
  std::string mode = "lockstep";  ///< lockstep: reliable keep-all readers; realtime: best effort (like kairos-echo)
  double duration = 0;            ///< seconds; 0: until the run stops
  double max_mb = 1024;           ///< for the message when the file is full
  bool quiet = false;
  /// Lockstep start gate: the clock reader is made only once each of these
  /// topics has a matched writer (or after gate_timeout s, with a warning).
  /// With the plant waiting for this reader (kairos-plant --clock-readers),
  /// no step is written before the recorder hears every writer, so a late
  /// match cannot lose samples beyond a writer's history.
  std::vector<std::string> gate;
  double gate_timeout = 60;
};

/// Records `topics` into `file`; returns the process exit code.
int record(dds::Participant& p, RecordingWriter& file, const std::vector<std::string>& topics, const RecorderOptions& o);

}  // namespace kairos::tools
