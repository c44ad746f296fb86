#include "kairos/sim/batch.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <sstream>
#include <stdexcept>
#include <thread>

#include "kairos/sim/run.hpp"
#include "kairos/summary.hpp"

namespace kairos::sim {

std::vector<BatchRun> plan_batch(const std::string& scenario_path, const std::vector<Override>& overrides,
                                 const std::string& resolved, const std::string& out_dir, const std::vector<double>& scales,
                                 const std::vector<std::uint64_t>& seeds, bool per_scale_dirs) {
  namespace fs = std::filesystem;
  std::vector<BatchRun> jobs;
  const auto per_seed = resolved_scenario_yaml_per_seed(scenario_path, overrides, seeds);  // one parse for all seeds
  for (double s : scales) {
    const std::string dir = per_scale_dirs ? (fs::path(out_dir) / scale_dir_name(s)).string() : out_dir;
    if (seeds.empty()) jobs.push_back({s, std::nullopt, dir, resolved});
    for (std::size_t j = 0; j < seeds.size(); ++j)
      jobs.push_back({s, seeds[j], (fs::path(dir) / ("seed-" + std::to_string(seeds[j]))).string(), per_seed[j]});
  }
  return jobs;
}

std::vector<nlohmann::json> run_batch(const Scenario& scenario, const std::vector<BatchRun>& jobs, int workers,
                                      const std::function<void(std::size_t)>& done) {
  std::vector<nlohmann::json> out(jobs.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr error;
  std::mutex error_mutex;
  auto work = [&] {
    for (std::size_t i; (i = next.fetch_add(1)) < jobs.size();) {
      try {
        Scenario s = scenario;  // one copy a run: the seed is the run's own
        if (jobs[i].seed) s.faults.seed = *jobs[i].seed;
        RunOptions o;
        o.out_dir = jobs[i].out_dir;
        o.resolved_yaml = jobs[i].resolved_yaml;
        out[i] = run_to_directory(s, jobs[i].scale, o);
        if (jobs[i].seed) out[i]["seed"] = *jobs[i].seed;
        if (done) done(i);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        if (!error) error = std::current_exception();
        next = jobs.size();  // the others stop after their current run
      }
    }
  };
  const int n = std::max(1, std::min<int>(workers, static_cast<int>(jobs.size())));
  std::vector<std::thread> pool;
  for (int w = 1; w < n; ++w) pool.emplace_back(work);
  work();  // this thread is a worker too
  for (auto& t : pool) t.join();
  if (error) std::rethrow_exception(error);
  return out;
}

std::vector<std::uint64_t> parse_seeds(const std::string& text) {
  std::vector<std::uint64_t> out;
  std::stringstream ss(text);
  auto number = [&](const std::string& item, const std::string& part) {
    std::size_t used = 0;
    unsigned long long v = 0;
    try {
      if (part.empty() || part[0] == '-' || part[0] == '+') throw std::invalid_argument("");
      v = std::stoull(part, &used);
    } catch (const std::exception&) {
      used = std::string::npos;
    }
    if (used != part.size()) throw std::invalid_argument("--seeds: '" + item + "' is not a seed or a range A-B (e.g. 1-100 or 1,2,5-9)");
    return static_cast<std::uint64_t>(v);
  };
  for (std::string item; std::getline(ss, item, ',');) {
    const auto dash = item.find('-');
    if (dash == std::string::npos) {
      out.push_back(number(item, item));
      continue;
    }
    const auto a = number(item, item.substr(0, dash)), b = number(item, item.substr(dash + 1));
    if (b < a) throw std::invalid_argument("--seeds: '" + item + "' is an empty range");
    if (b - a >= 100000) throw std::invalid_argument("--seeds: '" + item + "' has more than 100000 seeds");
    for (auto v = a; v <= b; ++v) out.push_back(v);
  }
  if (out.empty()) throw std::invalid_argument("--seeds: needs at least one seed");
  return out;
}

double percentile(std::vector<double> v, double p) {
  v.erase(std::remove_if(v.begin(), v.end(), [](double x) { return std::isnan(x); }), v.end());
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = std::clamp(p, 0.0, 1.0) * static_cast<double>(v.size() - 1);
  const auto lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

namespace {
double number(const nlohmann::json& j) { return j.is_number() ? j.get<double>() : std::numeric_limits<double>::quiet_NaN(); }

nlohmann::json spread(const std::vector<double>& v) {
  auto f = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(nullptr); };
  return {{"min", f(percentile(v, 0.0))}, {"p5", f(percentile(v, 0.05))}, {"p50", f(percentile(v, 0.5))},
          {"p95", f(percentile(v, 0.95))}, {"max", f(percentile(v, 1.0))}};
}
}  // namespace

nlohmann::json seed_statistics(const std::vector<nlohmann::json>& runs) {
  std::vector<double> entry, error, cost, refused, held;
  long met = 0;
  for (const auto& r : runs) {
    entry.push_back(number(r.value("entry_time_s", nlohmann::json())));
    error.push_back(number(r.value("formation_error_final", nlohmann::json())));
    cost.push_back(r.contains("cost") ? number(r["cost"].value("total", nlohmann::json())) : std::nan(""));
    refused.push_back(r.contains("messages") ? number(r["messages"].value("rejected", nlohmann::json())) : std::nan(""));
    held.push_back(r.contains("messages") ? number(r["messages"].value("held_steps", nlohmann::json())) : std::nan(""));
    if (r.value("deadline_met", false)) ++met;
  }
  return {{"scale", runs.empty() ? nlohmann::json(nullptr) : runs.front().value("scale", nlohmann::json())},
          {"runs", runs.size()},
          {"deadline_met", met},
          {"entry_time_s", spread(entry)},
          {"formation_error_final", spread(error)},
          {"J", spread(cost)},
          {"refused_samples", spread(refused)},
          {"held_steps", spread(held)}};
}

std::vector<nlohmann::json> seed_statistics_by_scale(const std::vector<nlohmann::json>& runs, std::size_t seeds) {
  std::vector<nlohmann::json> out;
  for (std::size_t a = 0; seeds > 0 && a + seeds <= runs.size(); a += seeds)
    out.push_back(seed_statistics(std::vector<nlohmann::json>(runs.begin() + static_cast<long>(a), runs.begin() + static_cast<long>(a + seeds))));
  return out;
}

std::string seed_table(const std::vector<nlohmann::json>& statistics) {
  std::string t = "| scale | runs | deadline met | figure | min | p5 | p50 | p95 | max |\n|---|---|---|---|---|---|---|---|---|\n";
  auto cell = [](const nlohmann::json& v) {
    if (!v.is_number()) return std::string("—");
    char b[32];
    std::snprintf(b, sizeof b, "%.4g", v.get<double>());
    return std::string(b);
  };
  for (const auto& s : statistics)
    for (const char* key : {"entry_time_s", "formation_error_final", "J", "refused_samples", "held_steps"}) {
      const auto& d = s[key];
      t += "| " + cell(s["scale"]) + " | " + std::to_string(s["runs"].get<long>()) + " | " + std::to_string(s["deadline_met"].get<long>()) +
           " | " + key + " | " + cell(d["min"]) + " | " + cell(d["p5"]) + " | " + cell(d["p50"]) + " | " + cell(d["p95"]) + " | " +
           cell(d["max"]) + " |\n";
    }
  return t;
}

}  // namespace kairos::sim
