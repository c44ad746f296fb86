#include "kairos/sim/run.hpp"

#include <chrono>
#include <filesystem>

#include "kairos/files.hpp"
#include "kairos/summary.hpp"

namespace kairos::sim {

nlohmann::json run_to_directory(const Scenario& s, double scale, const RunOptions& o) {
  namespace fs = std::filesystem;
  fs::create_directories(o.out_dir);
  if (!o.resolved_yaml.empty()) write_atomically((fs::path(o.out_dir) / "scenario.resolved.yaml").string(), o.resolved_yaml);
  const auto t0 = std::chrono::steady_clock::now();
  Simulation sim(s, scale);
  RunStatistics stats(s, sim.design().lambda_x);
  TelemetryWriter telemetry((fs::path(o.out_dir) / "telemetry.csv").string(), s.followers_count(), s.n, s.m,
                            s.weight_columns());
  const long steps = s.time.steps();
  const long every = std::max(1L, steps / 20);
  sim.run([&](StepRecord& r) {
    stats.add(r);
    telemetry.write(r);
    if (o.progress && r.k % every == 0) o.progress(static_cast<double>(r.k) / static_cast<double>(steps));
  });
  telemetry.close();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  auto summary = build_summary(s, scale, sim.design(), stats, sim.agent_reports(), wall);
  summary["mode"] = "in-process";
  summary["messages"] = sim.messages();
  summary["silent_agents"] = sim.silent_agents();
  write_atomically((fs::path(o.out_dir) / "summary.json").string(), summary.dump(2) + "\n");
  return summary;
}

}  // namespace kairos::sim
