#include "report.hpp"

#include <filesystem>
#include <fstream>
#include <set>

#include "kairos/dds/process.hpp"
#include "kairos/files.hpp"
#include "preflight.hpp"
#include "recording.hpp"

namespace fs = std::filesystem;

namespace kairos::tools {

namespace {
nlohmann::json read_json(const fs::path& path) {
  std::ifstream in(path);
  if (!in) return nullptr;
  auto j = nlohmann::json::parse(in, nullptr, false);
  return j.is_discarded() ? nlohmann::json(nullptr) : j;
}

// Per topic, the most steps one of the run's links accepted.
std::map<std::string, long long> accepted_per_topic(const nlohmann::json& summary) {
  std::map<std::string, long long> most;
  auto add = [&most](const nlohmann::json& links) {
    if (!links.is_array()) return;
    for (const auto& l : links)
      if (l.contains("topic") && l.contains("accepted") && l["accepted"].is_number_integer()) {
        auto& m = most[l["topic"].get<std::string>()];
        m = std::max(m, l["accepted"].get<long long>());
      }
  };
  if (summary.contains("plant_links")) add(summary["plant_links"]);
  if (summary.contains("agents") && summary["agents"].is_array())
    for (const auto& a : summary["agents"])
      if (a.contains("bus") && a["bus"].contains("links")) add(a["bus"]["links"]);
  return most;
}

}  // namespace

nlohmann::json recording_report(const std::string& file, const nlohmann::json& summary, const Child& recorder) {
  nlohmann::json r{{"file", file}, {"recorder", recorder.describe()}, {"complete", false}};
  if (!fs::exists(file)) return r["error"] = "no recording was written (see logs/kairos-record.log)", r;
  try {
    const RecordingReader rec(file);
    std::map<std::string, std::set<long long>> steps;
    std::map<std::string, long long> samples;
    rec.for_each("", [&](const RecordedSample& s) {
      steps[s.topic].insert(s.step);
      ++samples[s.topic];
      return true;
    });
    // The topics it was asked for (meta "topics"), recorded or not.
    std::set<std::string> asked;
    const auto& meta = rec.meta();
    if (const auto t = meta.find("topics"); t != meta.end())
      for (std::size_t at = 0; at <= t->second.size();) {
        const auto comma = std::min(t->second.find(',', at), t->second.size());
        if (comma > at) asked.insert(t->second.substr(at, comma - at));
        at = comma + 1;
      }
    const auto accepted = accepted_per_topic(summary);
    long long total = 0, missed = 0;
    nlohmann::json topics = nlohmann::json::object();
    for (const auto& topic : asked) {
      const long long distinct = static_cast<long long>(steps[topic].size());
      nlohmann::json t{{"samples", samples[topic]}, {"steps", distinct}};
      if (const auto a = accepted.find(topic); a != accepted.end()) {
        t["accepted_by_a_link"] = a->second;
        t["missed_at_least"] = std::max(0LL, a->second - distinct);
        missed += t["missed_at_least"].get<long long>();
      }
      total += samples[topic];
      topics[topic] = t;
    }
    r["samples"] = total;
    r["topics"] = topics;
    r["missed_at_least"] = missed;
    r["complete"] = recorder.succeeded() && missed == 0 && !asked.empty();
  } catch (const std::exception& e) {
    r["error"] = e.what();
  }
  return r;
}

long participant_renewals(const std::string& log_dir, const std::string& name) {
  long n = 0;
  for (int restart = 0;; ++restart) {
    std::ifstream in(log_file(log_dir, name, restart));
    if (!in) break;
    for (std::string line; std::getline(in, line);)
      if (line.find(dds::kParticipantRenewedLog) != std::string::npos) ++n;
  }
  return n;
}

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
    procs.push_back({{"name", c.name}, {"pid", c.pid}, {"exit_status", c.describe()}, {"ok", !c.failed()}, {"restarts", c.restarts},
                     {"participant_renewals", participant_renewals((fs::path(dir) / "logs").string(), c.name)}});
  s["processes"] = procs;
  nlohmann::json events = r.events;
  for (const auto& e : schedule.events()) events.push_back(e);
  if (!events.empty()) s["process_faults"] = events;
  if (o.record)
    for (const auto& c : children)
      if (c.name == "kairos-record") s["recording"] = recording_report(recording_path(dir), s, c);
  if (!r.failure.empty()) {
    s["failure"] = r.failure;
    s["verdict"] = "FAILED: " + r.failure;
  }
  if (r.interrupted) s["verdict"] = "INTERRUPTED by the user";
  write_atomically(path.string(), s.dump(2) + "\n");
  return s;
}

}  // namespace kairos::tools
