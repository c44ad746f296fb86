#include "kairos/summary.hpp"

#include <cstdio>
#include <cmath>
#include <filesystem>
#include <sstream>
#include <fstream>
#include <stdexcept>

#include "kairos/json_values.hpp"

namespace kairos {
namespace {
std::string cell(const nlohmann::json& j, const char* key, const char* f) {
  if (!j.contains(key) || j[key].is_null()) return "never";
  if (j[key].is_boolean()) return j[key].get<bool>() ? "yes" : "NO";
  if (j[key].is_string()) return j[key].get<std::string>();
  if (!j[key].is_number()) return "?";
  char b[64];
  std::snprintf(b, sizeof b, f, j[key].get<double>());
  return b;
}
}  // namespace

std::vector<double> parse_scales(const std::string& text) {
  std::vector<double> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (...) {
      used = 0;
    }
    if (item.empty() || used != item.size() || !std::isfinite(v) || v < 0)
      throw std::invalid_argument("--sweep: '" + item + "' is not a scale >= 0 (expected e.g. 0.5,1,1.5)");
    out.push_back(v);
  }
  if (out.empty()) throw std::invalid_argument("--sweep: needs at least one scale");
  return out;
}

std::string scale_dir_name(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "scale-%g", s);
  return buf;
}

namespace {

bool interrupted(const nlohmann::json& j) {
  return j.contains("completed") && j["completed"].is_boolean() && !j["completed"].get<bool>();
}

// What the bus refused, held and left silent: "12 / 30 / agent 2" (faults runs only).
std::string bus_cell(const nlohmann::json& j) {
  const nlohmann::json m = j.contains("messages") ? j["messages"] : nlohmann::json::object();
  std::string silent;
  if (j.contains("silent_agents") && j["silent_agents"].is_array())
    for (const auto& a : j["silent_agents"]) silent.append(silent.empty() ? "agent " : ", ").append(std::to_string(a.value("agent", 0)));
  return std::to_string(m.value("rejected", 0L)) + " / " + std::to_string(m.value("held_steps", 0L)) + " / " +
         (silent.empty() ? std::string("none") : silent);
}

bool bus_eventful(const nlohmann::json& j) {
  const nlohmann::json m = j.contains("messages") ? j["messages"] : nlohmann::json::object();
  return m.value("rejected", 0L) > 0 || m.value("held_steps", 0L) > 0 ||
         (j.contains("silent_agents") && j["silent_agents"].is_array() && !j["silent_agents"].empty());
}

// The hand-over columns of a certified-learning run.
std::string learning_cells(const nlohmann::json& j, const nlohmann::json& cost) {
  std::string accepted;
  if (j.contains("agents"))
    for (const auto& a : j["agents"]) {
      if (!accepted.empty()) accepted.push_back('/');
      accepted.append(std::to_string(a.value("updates_accepted", 0L)));
    }
  const nlohmann::json after = cost.contains("after_handover") ? cost["after_handover"] : nlohmann::json::object();
  std::string after_cell = cell(after, "total", "%.1f");
  if (after.contains("from_s")) after_cell.append(" (from ").append(cell(after, "from_s", "%.2f")).append(" s)");
  if (accepted.empty()) accepted = "?";
  return std::string(" ").append(accepted).append(" | ").append(after.empty() ? std::string("none") : after_cell).append(" |");
}

}  // namespace

std::string summary_table(const std::vector<nlohmann::json>& runs) {
  bool learning = false, bus = false;
  // Hand-over columns for certified learning (the paper's law hands nothing over);
  // a bus column when something was refused, held or silent.
  for (const auto& j : runs) {
    learning = learning || (j.value("learning", false) && j.value("learning_method", "") == "certified_off_policy");
    bus = bus || bus_eventful(j);
  }
  std::string t = "| scale | mode | ||chi(0)|| | entry time [s] | deadline met | max|u_c| | final ||e|| | J |";
  t += learning ? " hand-overs accepted | J after hand-over |" : "";
  t += bus ? " refused / held / silent |" : "";
  t += " critics | verdict |\n|---|---|---|---|---|---|---|---|";
  t += learning ? "---|---|" : "";
  t += bus ? "---|" : "";
  t += "---|---|\n";
  for (const auto& j : runs) {
    const bool stopped = interrupted(j);
    const std::string critics = stopped ? "n/a"
                                : !j.contains("critics_healthy") ? "?"
                                : j["critics_healthy"].get<bool>() ? "healthy"
                                                                   : "fell back";
    const std::string deadline = stopped ? "n/a: interrupted at " + cell(j, "interrupted_at_s", "%.2f") + " s" : cell(j, "deadline_met", "");
    const nlohmann::json cost = j.contains("cost") ? j["cost"] : nlohmann::json::object();
    t += "| " + cell(j, "scale", "%g") + " | " + (j.contains("mode") ? j["mode"].get<std::string>() : "in-process") +
         " | " + cell(j, "chi_norm_initial", "%.2f") + " | " + cell(j, "entry_time_s", "%.2f") + " | " + deadline + " | " +
         cell(j, "max_abs_u", "%.10g") + " | " + cell(j, "formation_error_final", "%.4f") + " | " + cell(cost, "total", "%.1f") + " |";
    if (learning) t += learning_cells(j, cost);
    if (bus) t.append(" ").append(bus_cell(j)).append(" |");
    t += " " + critics + " | " + cell(j, "verdict", "") + " |\n";
  }
  return t;
}

nlohmann::json message_summary(const std::map<std::string, long>& plant_rejected, long plant_held,
                               const std::vector<nlohmann::json>& reports, long step_repeats) {
  std::map<std::string, long> by_reason = plant_rejected;
  long held = plant_held;
  for (const auto& r : reports) {
    if (!r.contains("bus")) continue;
    for (const auto& l : r["bus"]["links"]) {
      for (const auto& [k, v] : l["rejected"].items()) by_reason[k] += v.get<long>();
      held += l["held"].get<long>();
    }
  }
  long total = 0;
  for (const auto& [k, v] : by_reason) total += v;
  return {{"rejected", total}, {"rejected_by_reason", by_reason}, {"held_steps", held}, {"step_repeats", step_repeats}};
}

nlohmann::json build_summary(const Scenario& s, double scale, const DeadlineDesign& d, const RunStatistics& st,
                             const std::vector<nlohmann::json>& agent_reports, double wall) {
  nlohmann::json j;
  j["scenario"] = s.name;
  j["scale"] = scale;
  j["dt"] = s.time.dt;
  j["steps"] = st.steps() - 1;
  j["horizon_s"] = s.time.horizon;
  j["learning"] = s.learning.enabled;
  j["learning_method"] = s.learning.method == LearningSpec::Method::CertifiedOffPolicy ? "certified_off_policy" : "paper";
  j["deadline_s"] = s.deadline.t_p;
  j["residual_radius"] = s.deadline.residual_radius;
  j["chi_norm_initial"] = st.chi_norm_initial();
  j["chi_norm_final"] = number_or_null(st.chi_norm_final());
  j["formation_error_final"] = number_or_null(st.formation_error_final());
  // The chi verdict bounds the formation error only through sigma_min(H).
  const double sigma_h = s.graph.sigma_min_h();
  j["formation"] = {{"sigma_min_H", sigma_h},
                    {"error_bound_at_radius", sigma_h > 0 ? nlohmann::json(s.deadline.residual_radius / sigma_h) : nlohmann::json(nullptr)},
                    {"error_final", number_or_null(st.formation_error_final())},
                    {"tolerance", s.deadline.formation_tolerance ? nlohmann::json(*s.deadline.formation_tolerance) : nlohmann::json(nullptr)}};
  const auto entry = st.entry_time();
  j["entry_time_s"] = entry ? nlohmann::json(*entry) : nlohmann::json(nullptr);
  j["deadline_met"] = entry.has_value() && *entry <= s.deadline.t_p;
  j["max_abs_u"] = st.max_abs_command();
  j["u_bar"] = to_json(s.control.u_bar);
  auto offsets = nlohmann::json::array();
  for (const auto& f : s.followers) offsets.push_back(to_json(f.offset));
  j["offsets"] = offsets;
  j["command_bound_held"] = st.command_bound_held();
  {
    const auto c = st.cost();
    nlohmann::json cost{{"total", c.total},
                        {"per_agent", c.per_agent},
                        {"includes", "int Q_ii(chi_i) + U(u_i) dt on the true chi_i and the applied command; "
                                     "no adversarial or neighbour-utility terms"}};
    if (c.latest_first_handover_s)
      cost["after_handover"] = {{"from_s", *c.latest_first_handover_s},
                                {"earliest_first_handover_s", *c.earliest_first_handover_s},
                                {"agents_handed_over", c.agents_handed_over},
                                {"total", c.after_handover_total},
                                {"per_agent", c.after_handover_per_agent}};
    else
      cost["after_handover"] = nullptr;
    j["cost"] = cost;
  }
  j["nonfinite_values"] = st.nonfinite_values();
  j["wall_time_s"] = wall;
  j["design"] = {{"T_p", d.t_p},
                 {"informativity_bound_s", d.informativity_bound},
                 {"T_max", d.t_max},
                 {"T_W", d.t_w},
                 {"T_X", d.t_x},
                 {"C_gamma", d.c_gamma},
                 {"frak_C_mu_nu", d.frak_c},
                 {"Lambda_X", d.lambda_cap_x},
                 {"rho_window", d.rho_window},
                 {"lambda_x", d.lambda_x},
                 {"lambda_x_required", d.lambda_x_required},
                 {"lambda_x_synthesised", d.lambda_x_synthesised}};
  auto agents = nlohmann::json::array();
  bool all_healthy = true;
  for (const auto& r : agent_reports) {
    all_healthy = all_healthy && r.contains("critic_health") && r["critic_health"] == "healthy";
    agents.push_back(r);
  }
  if (static_cast<int>(agent_reports.size()) != s.followers_count()) all_healthy = false;
  j["critics_healthy"] = all_healthy;
  j["agents"] = agents;
  // A one-line verdict for people.
  char buf[160];
  if (entry)
    std::snprintf(buf, sizeof buf, " (entry at %.2f s, T_p = %g s)", *entry, s.deadline.t_p);
  else
    std::snprintf(buf, sizeof buf, " (||chi|| never stayed within %g)", s.deadline.residual_radius);
  std::string verdict = std::string(j["deadline_met"].get<bool>() ? "deadline met" : "deadline MISSED") + buf;
  if (static_cast<int>(agent_reports.size()) != s.followers_count())
    verdict += "; reports missing from " + std::to_string(s.followers_count() - static_cast<int>(agent_reports.size())) +
               " agent(s)";
  else if (!all_healthy)
    verdict += "; some critics diverged and fell back";
  if (entry && sigma_h > 0 && sigma_h < 1.0) {  // a chi verdict that says little about the formation
    char b[160];
    std::snprintf(b, sizeof b, "; ||chi|| <= %g bounds ||e|| only by %.3g (sigma_min(H) = %.3g), final ||e|| %.3g",
                  s.deadline.residual_radius, s.deadline.residual_radius / sigma_h, sigma_h, st.formation_error_final());
    verdict += b;
  }
  std::string lost;  // replay stacks that lost rank after T_E
  for (const auto& r : agent_reports)
    if (r.contains("informativity_lost_at_s") && r["informativity_lost_at_s"].is_number()) {
      char b[64];
      std::snprintf(b, sizeof b, "%s%d at %.2f s", lost.empty() ? "" : ", ", r.value("id", 0), r["informativity_lost_at_s"].get<double>());
      lost += b;
    }
  if (!lost.empty()) verdict += "; the replay stack lost rank after T_E (agent " + lost + ")";
  if (!st.command_bound_held()) verdict += "; the command bound was violated";
  if (st.nonfinite_values() > 0) verdict += "; non-finite values in the telemetry";
  j["verdict"] = verdict;
  return j;
}

}  // namespace kairos
