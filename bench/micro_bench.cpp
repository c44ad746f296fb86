// Micro-benchmarks of the hot paths (Google Benchmark). Run by bench/run.sh.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cmath>
#include <cstdlib>

#include "kairos/deadline.hpp"
#include "kairos/agent/follower.hpp"
#include "kairos/plant/plant.hpp"
#include "kairos/scenario.hpp"
#include "kairos/sim/simulation.hpp"

using namespace kairos;

// Heap allocations per step, counted by interposing the C allocator (Eigen's
// dynamic matrices allocate with malloc, not operator new). glibc exports
// __libc_malloc & co.; this binary's malloc, calloc and realloc count and call them (free stays glibc's).
// Counted only between count_allocations(true) and (false), on any thread.
namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void count_allocations(bool on) { g_counting.store(on, std::memory_order_relaxed); }
}  // namespace
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* malloc(std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(n);
}
void* calloc(std::size_t k, std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_calloc(k, n);
}
void* realloc(void* p, std::size_t n) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_realloc(p, n);
}
}

namespace {
/// Runs `step` `n` times with counting on; allocations per call.
template <class F>
double allocations_per_call(F&& step, int n = 100) {
  g_allocations = 0;
  count_allocations(true);
  for (int i = 0; i < n; ++i) step();
  count_allocations(false);
  return static_cast<double>(g_allocations.load()) / n;
}
const std::string kPaper = KAIROS_SOURCE_DIR "/deploy/scenarios/paper.yaml";
const std::string kBaseline = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-baseline.yaml";
const std::string kLearned = KAIROS_SOURCE_DIR "/deploy/scenarios/paper-learned.yaml";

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
  const auto in = inputs_at(s, k * s.time.dt);
  state.counters["allocs_per_step"] = allocations_per_call([&] {
    auto out = c.step(k, k * s.time.dt, in.x, in.nbs, in.leader);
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
