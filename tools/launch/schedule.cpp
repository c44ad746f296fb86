#include "schedule.hpp"

#include <stdexcept>

namespace kairos::tools {

Partition parse_partition(const std::string& text) {
  const auto a = text.find(':'), b = text.rfind(':');
  Partition p;
  try {
    if (a == std::string::npos || a == b || a == 0) throw std::invalid_argument("");
    std::size_t used_from = 0, used_to = 0;
    const std::string from = text.substr(a + 1, b - a - 1), to = text.substr(b + 1);
    p.name = text.substr(0, a);
    p.from = std::stod(from, &used_from);
    p.to = std::stod(to, &used_to);
    if (used_from != from.size() || used_to != to.size()) throw std::invalid_argument("");
  } catch (const std::exception&) {
    throw std::invalid_argument("--partition '" + text + "': expected NAME:FROM:TO, e.g. kairos-agent-2:5:8");
  }
  if (!(p.to > p.from) || p.from < 0) throw std::invalid_argument("--partition '" + text + "': expected 0 <= FROM < TO (s of run time)");
  return p;
}

ProcessSchedule::ProcessSchedule(const std::vector<ProcessFault>& faults, std::vector<Partition> partitions, double dt) : dt_(dt) {
  for (const auto& f : faults) faults_.push_back({f});
  for (auto& p : partitions) partitions_.push_back({std::move(p)});
}

std::vector<ScheduledAction> ProcessSchedule::due(long step, const std::function<bool(const std::string&)>& dead) {
  std::vector<ScheduledAction> out;
  if (step < 0) return out;
  const double t = static_cast<double>(step) * dt_;
  constexpr double eps = 1e-9;
  for (auto& f : faults_) {
    const std::string name = f.fault.name();
    if (f.kill_step < 0 && t >= f.fault.at - eps && !dead(name)) {
      f.kill_step = step;
      out.push_back({ScheduledAction::Kind::Kill, name,
                     f.fault.process == ProcessFault::Process::Agent ? f.fault.agent : 0});
    }
    if (f.kill_step >= 0 && f.restart_step < 0 && f.fault.restart_after && t >= f.fault.at + *f.fault.restart_after - eps &&
        dead(name)) {
      f.restart_step = step;
      out.push_back({ScheduledAction::Kind::Restart, name});
    }
  }
  for (auto& c : partitions_) {
    if (c.down_step < 0 && t >= c.p.from - eps) {
      c.down_step = step;
      out.push_back({ScheduledAction::Kind::CutOff, c.p.name});
    }
    if (c.down_step >= 0 && c.up_step < 0 && t >= c.p.to - eps) {
      c.up_step = step;
      out.push_back({ScheduledAction::Kind::Reconnect, c.p.name});
    }
  }
  return out;
}

nlohmann::json ProcessSchedule::events() const {
  auto step_or_null = [](long s) { return s >= 0 ? nlohmann::json(s) : nlohmann::json(nullptr); };
  auto out = nlohmann::json::array();
  for (const auto& c : partitions_) {
    if (c.down_step < 0) continue;
    nlohmann::json e{{"process", c.p.name}, {"event", "partitioned"}, {"from_s", c.p.from}, {"to_s", c.p.to}, {"down_at_step", c.down_step}};
    if (c.up_step >= 0) e["up_at_step"] = c.up_step;
    out.push_back(e);
  }
  for (const auto& f : faults_) {
    nlohmann::json e{{"process", f.fault.name()}, {"event", "scheduled kill"}, {"at_s", f.fault.at}};
    e["killed_at_step"] = step_or_null(f.kill_step);
    e["restart_after_s"] = f.fault.restart_after ? nlohmann::json(*f.fault.restart_after) : nlohmann::json(nullptr);
    e["restarted_at_step"] = step_or_null(f.restart_step);
    out.push_back(e);
  }
  return out;
}

}  // namespace kairos::tools
