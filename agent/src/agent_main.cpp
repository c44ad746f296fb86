// kairos-agent --id I: one follower's controller on the bus (agent_process.hpp).
#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "agent_process.hpp"

using namespace kairos;
using namespace kairos::dds;

int main(int argc, char** argv) {
  ProcessOptions o;
  AgentRun run;
  return process_main(
      "kairos-agent: one follower's IRL controller on the bus. It reads its own state, its neighbours'\n"
      "status and (if pinned) the leader, and publishes its status and its bounded command.",
      argc, argv, o,
      [&](CLI::App& app) {
        app.add_option("--id", run.id, "follower id (1..N)")->required()->check(CLI::PositiveNumber);
        app.add_option("--test-drop-command", run.drop_command_at,
                       "testing: do not send the command of this step the first time (the plant must recover)");
        app.add_option("--test-delay-command", run.delay_command_ms,
                       "testing: write every command this many milliseconds after computing it (a late agent;\n"
                       "in real time the plant must still time those commands)")
            ->check(CLI::Range(0.0, 10000.0));
        app.add_option("--test-stall-participants", run.stall_participants,
                       "testing: the first N participants join a partition no peer uses (a stalled secure startup;\n"
                       "the agent renews them, --renew-participant-after)")
            ->check(CLI::NonNegativeNumber);
        app.add_flag("--resume", run.resume,
                     "restart after a crash: join at the plant's current step with the learned state of\n"
                     "<run-dir>/checkpoints/agent-<id>.json (a missing checkpoint starts from the scenario's critic)");
      },
      [&] {
        spdlog::set_pattern("[%H:%M:%S.%e] [kairos-agent " + std::to_string(run.id) + "] [%l] %v");
        const Scenario s = load_process_scenario(o);
        if (run.id > s.followers_count())
          throw ScenarioError(o.scenario, "followers", "--id " + std::to_string(run.id) + " names no follower (the scenario has " +
                                                         std::to_string(s.followers_count()) + ")");
        return run_agent(o, s, run);
      });
}
