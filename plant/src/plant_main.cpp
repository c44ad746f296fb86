// kairos-plant: the followers' true dynamics and the clock of a Kairos run (plant_process.hpp).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "plant_process.hpp"

using namespace kairos;
using namespace kairos::dds;

int main(int argc, char** argv) {
  ProcessOptions o;
  int clock_readers = 0;
  return process_main(
      "kairos-plant: the followers' true dynamics and the clock of a Kairos run; writes telemetry.csv and\n"
      "summary.json to --run-dir. Started by kairos-launch; run by hand with the same --domain and --run-id\n"
      "as the other processes.",
      argc, argv, o,
      [&](CLI::App& app) {
        app.add_option("--clock-readers", clock_readers,
                       "lockstep start: also wait for this many more readers of kairos/clock than the leader (and the\n"
                       "attacker); kairos-launch sets it for its recorder and clock observer")
            ->check(CLI::Range(0, 64))->capture_default_str();
      },
      [&] {
        spdlog::set_pattern("[%H:%M:%S.%e] [kairos-plant] [%l] %v");
        const Scenario s = load_process_scenario(o);
        return run_plant(o, s, clock_readers);
      });
}
