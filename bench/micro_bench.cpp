// Micro-benchmarks of the hot paths (Google Benchmark). Run by bench/run.sh.
#include <benchmark/benchmark.h>

#include <cmath>

#include "kairos/deadline.hpp"
#include "kairos/agent/follower.hpp"
#include "kairos/plant/plant.hpp"
#include "kairos/scenario.hpp"
#include "kairos/sim/simulation.hpp"
#include "support/allocation_counter.hpp"
#include "support/synthetic_inputs.hpp"

using namespace kairos;

namespace {
using kairos::testing::allocations_per_call;  // tests/support/allocation_counter.hpp
const std::string kPaper = KAIROS_SOURCE_DIR "/deploy/scenarios/paper.yaml";
const std::string kBaseline = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml";
const std::string kLearned = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml";

using kairos::testing::inputs_at;
using kairos::testing::keep_learning;

void agent_step(benchmark::State& state, const Scenario& s) {
  agent::FollowerController c(s, 0, design_deadline(s));
  long k = 0;
  // Warm up past the replay interval so that the stack is full (80 samples).
  for (; k * s.time.dt <= s.learning.replay.stop + 0.1; ++k) {
    const auto in = inputs_at(s, k * s.time.dt);
    c.step(k, k * s.time.dt, in.x, in.nbs, in.leader);
  }
  for (auto _ : state) {
    state.PauseTiming();
    const auto in = inputs_at(s, k * s.time.dt);
    state.ResumeTiming();
    const auto& out = c.step(k, k * s.time.dt, in.x, in.nbs, in.leader);
    benchmark::DoNotOptimize(out);
    ++k;
  }
  state.counters["replay_samples"] = c.replay_stack().size();
  state.counters["learning"] = c.learning();
  const auto in = inputs_at(s, k * s.time.dt);
  state.counters["allocs_per_step"] = allocations_per_call([&] {
    const auto& out = c.step(k, k * s.time.dt, in.x, in.nbs, in.leader);
    benchmark::DoNotOptimize(out);
    ++k;
  });
}

void BM_AgentStep_Learning(benchmark::State& state) { agent_step(state, load_scenario(kPaper, keep_learning())); }
void BM_AgentStep_FixedCritic(benchmark::State& state) { agent_step(state, load_scenario(kBaseline)); }
// The shipped learner (paper-learned.yaml: certified off-policy, a hand-over attempt every 100 steps).
void BM_AgentStep_CertifiedLearning(benchmark::State& state) { agent_step(state, load_scenario(kLearned)); }

void BM_PlantStep(benchmark::State& state) {
  const Scenario s = load_scenario(kPaper);
  plant::Plant p(s, 1.0);
  const std::vector<Vec> u(4, Vec::Constant(2, 0.5));
  for (auto _ : state) p.step(u);
  benchmark::DoNotOptimize(p.state(0));
  state.counters["allocs_per_step"] = allocations_per_call([&] { p.step(u); });
}

void BM_ScenarioLoad(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(load_scenario(kPaper));
}

void sim_run(benchmark::State& state, const Scenario& s) {
  for (auto _ : state) {
    sim::Simulation sim(s, 1.0);
    long rows = 0;
    sim.run([&](const StepRecord&) { ++rows; });
    benchmark::DoNotOptimize(rows);
  }
  state.counters["steps"] = static_cast<double>(s.time.steps());
  // Heap allocations per simulated step: the bus model (messages, links,
  // faults) and the records, on top of the allocation-free agent and plant steps.
  state.counters["allocs_per_step"] = allocations_per_call(
      [&] {
        sim::Simulation sim(s, 1.0);
        sim.run([](const StepRecord&) {});
      },
      1) / static_cast<double>(s.time.steps() + 1);
}
void BM_Sim60s_Baseline(benchmark::State& state) { sim_run(state, load_scenario(kBaseline)); }
void BM_Sim60s_PaperLiteral(benchmark::State& state) { sim_run(state, load_scenario(kPaper)); }
void BM_Sim60s_Learning(benchmark::State& state) { sim_run(state, load_scenario(kPaper, keep_learning())); }

}  // namespace

BENCHMARK(BM_AgentStep_Learning)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AgentStep_FixedCritic)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AgentStep_CertifiedLearning)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStep)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ScenarioLoad)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Sim60s_Baseline)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sim60s_PaperLiteral)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sim60s_Learning)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
