// Micro-benchmarks of the hot paths (Google Benchmark). Run by bench/run.sh.
#include <benchmark/benchmark.h>

#include <cmath>

#include "kairos/deadline.hpp"
#include "kairos/agent/follower.hpp"
#include "kairos/plant/plant.hpp"
#include "kairos/scenario.hpp"
#include "kairos/sim/simulation.hpp"

using namespace kairos;

namespace {
const std::string kPaper = KAIROS_SOURCE_DIR "/deploy/scenarios/paper.yaml";
const std::string kBaseline = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml";

// Learning that never stops: the health limits out of the way.
std::vector<Override> keep_learning() {
  return {parse_override("learning.health.max_weight_norm=1e300"), parse_override("learning.health.max_residual=1e300")};
}

// A smooth synthetic trajectory for follower 1 and its neighbours.
struct Inputs {
  Vec x;
  std::vector<NeighbourStatus> nbs;
  Vec leader;
};
Inputs inputs_at(const Scenario& s, double t) {
  Inputs in;
  auto wave = [&](int i) {
    Vec x = s.followers[static_cast<std::size_t>(i)].x0;
    for (int c = 0; c < s.n; ++c) x(c) += 2.0 * std::sin(0.7 * t + c + i);
    return x;
  };
  in.x = wave(0);
  for (int j : s.graph.neighbours(0)) {
    const Vec xj = wave(j);
    in.nbs.push_back({j + 1, xj - s.followers[static_cast<std::size_t>(j)].offset, Vec::Ones(s.m), Vec::Ones(s.m),
                      Vec::Constant(s.m, 0.5 * std::sin(t))});
  }
  in.leader = s.leader.x0 + Vec::Constant(s.n, std::cos(0.3 * t));
  return in;
}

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
    auto out = c.step(k, k * s.time.dt, in.x, in.nbs, in.leader);
    benchmark::DoNotOptimize(out);
    ++k;
  }
  state.counters["replay_samples"] = c.replay_stack().size();
  state.counters["learning"] = c.learning();
}

void BM_AgentStep_Learning(benchmark::State& state) { agent_step(state, load_scenario(kPaper, keep_learning())); }
void BM_AgentStep_FixedCritic(benchmark::State& state) { agent_step(state, load_scenario(kBaseline)); }

void BM_PlantStep(benchmark::State& state) {
  const Scenario s = load_scenario(kPaper);
  plant::Plant p(s, 1.0);
  const std::vector<Vec> u(4, Vec::Constant(2, 0.5));
  for (auto _ : state) p.step(u);
  benchmark::DoNotOptimize(p.state(0));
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
}
void BM_Sim60s_Baseline(benchmark::State& state) { sim_run(state, load_scenario(kBaseline)); }
void BM_Sim60s_PaperLiteral(benchmark::State& state) { sim_run(state, load_scenario(kPaper)); }
void BM_Sim60s_Learning(benchmark::State& state) { sim_run(state, load_scenario(kPaper, keep_learning())); }

}  // namespace

BENCHMARK(BM_AgentStep_Learning)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AgentStep_FixedCritic)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_PlantStep)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_ScenarioLoad)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Sim60s_Baseline)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sim60s_PaperLiteral)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sim60s_Learning)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
