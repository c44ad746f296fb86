#pragma once
// summary.json: built the same way by kairos-sim and by the kairos-plant
// process (which gets the agents' parts as their end-of-run reports,
// kairos/agent/report.hpp). Below every process: the plant, kairos-sim and
// the launcher all build or read it with this code.
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "kairos/scenario.hpp"
#include "kairos/deadline.hpp"
#include "kairos/telemetry.hpp"

namespace kairos {

/// The summary.json of a finished run (fields in docs/outputs.md).
nlohmann::json build_summary(const Scenario& scenario, double scale, const DeadlineDesign& design,
                             const RunStatistics& stats, const std::vector<nlohmann::json>& agent_reports,
                             double wall_time_s);

/// summary.json's `messages`: every refused sample by reason, summed over
/// the plant's links (`plant_rejected`) and every agent's (their reports'
/// bus.links), the steps readers held a value, and the plant's step repeats.
nlohmann::json message_summary(const std::map<std::string, long>& plant_rejected, long plant_held,
                               const std::vector<nlohmann::json>& agent_reports, long step_repeats);

/// A Markdown table of run summaries, one row a run: scale, mode, ||chi(0)||,
/// entry time, deadline met, max|u_c|, final ||e||, critics, verdict.
std::string summary_table(const std::vector<nlohmann::json>& runs);

/// "0.5,1,2" -> {0.5, 1, 2}; throws std::invalid_argument naming a bad item.
std::vector<double> parse_scales(const std::string& text);
/// The run directory of one scale in a sweep: "scale-<s>".
std::string scale_dir_name(double scale);

}  // namespace kairos
