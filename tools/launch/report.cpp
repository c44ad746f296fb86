#include "report.hpp"

#include <filesystem>
#include <fstream>

#include "kairos/files.hpp"

namespace fs = std::filesystem;

namespace kairos::tools {

namespace {
nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  auto j = nlohmann::json::parse(in, nullptr, false);
  return j.is_discarded() ? nlohmann::json(nullptr) : j;
}
}  // namespace

nlohmann::json finish_summary(const LaunchOptions& o, const std::string& dir, const std::vector<Child>& children,
                              const ProcessSchedule& schedule, const RunOutcome& r) {
  const auto path = fs::path(dir) / "summary.json";
  nlohmann::json s = read_json(path);
  if (!s.is_object()) s = nlohmann::json::object();
  if (auto a = read_json(fs::path(dir) / "attacker.json"); !a.is_null()) s["attacker"] = a;  // what the spoofing attacker could do
  s["mode"] = o.mode;
  s["transport"] = o.transport;
  s["isolation"] = o.isolation;
  s["discovery"] = o.discovery;
  s["security"] = r.security_dir.empty() ? nlohmann::json("off") : nlohmann::json(r.security_dir);
  s["launch_wall_time_s"] = r.wall_s;
  if (s.contains("first_step_unix_s") && s["first_step_unix_s"].is_number())
    s["launch_to_first_step_s"] = s["first_step_unix_s"].get<double>() - r.start_unix_s;
  auto procs = nlohmann::json::array();
  for (const auto& c : children)
    procs.push_back({{"name", c.name}, {"pid", c.pid}, {"exit_status", c.describe()}, {"ok", !c.failed()}, {"restarts", c.restarts}});
  s["processes"] = procs;
  nlohmann::json events = r.events;
  for (const auto& e : schedule.events()) events.push_back(e);
  if (!events.empty()) s["process_faults"] = events;
  if (!r.failure.empty()) {
    s["failure"] = r.failure;
    s["verdict"] = "FAILED: " + r.failure;
  }
  if (r.interrupted) s["verdict"] = "INTERRUPTED by the user";
  write_atomically(path.string(), s.dump(2) + "\n");
  return s;
}

}  // namespace kairos::tools
