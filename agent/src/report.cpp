#include "kairos/agent/report.hpp"

#include <cmath>

#include "kairos/json_values.hpp"

namespace kairos::agent {

nlohmann::json agent_report(const Scenario& s, const FollowerController& a) {
  nlohmann::json aj;
  aj["id"] = a.index() + 1;
  const auto te = a.informativity_time();
  aj["informativity_time_s"] = te ? nlohmann::json(*te) : nlohmann::json(nullptr);
  aj["sigma_min"] = a.sigma_min();
  // The paper retains the informative stack after T_E: did it stay informative?
  aj["sigma_min_at_informativity"] = number_or_null(a.sigma_min_at_informativity());
  aj["sigma_min_lowest_after_informativity"] = number_or_null(a.sigma_min_lowest_after_informativity());
  const auto lost = a.informativity_lost_at();
  aj["informativity_lost_at_s"] = lost ? nlohmann::json(*lost) : nlohmann::json(nullptr);
  aj["replay_samples"] = a.replay_stack().size();
  aj["alpha_c"] = a.alpha_c();
  aj["alpha_c_required"] = number_or_null(a.last_gain().alpha_required);
  aj["weights_initial"] = to_json(a.initial_weights());
  aj["weights_final"] = to_json(a.weights());
  const double w0 = a.initial_weights().norm();
  aj["weights_relative_change"] = w0 > 0 ? (a.weights() - a.initial_weights()).norm() / w0 : 0.0;
  const auto& ho = a.handovers();
  if (s.separate_learner()) {
    aj["learner_basis"] = "quadratic_bowl";
    aj["learned_in_charge"] = a.learned_in_charge();
    aj["weights_in_charge"] = to_json(a.weights_in_charge());
  }
  const auto tr = a.transient_summary();
  const auto opt = [](const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); };
  aj["transient"] = {{"planned_slope", opt(tr.planned_slope)},
                     {"realized_slope", opt(tr.realized_slope)},
                     {"predicted_cost_planned", opt(tr.predicted_cost_planned)},
                     {"predicted_cost_realized", opt(tr.predicted_cost_realized)}};
  aj["updates_accepted"] = ho.accepted;
  aj["hand_over"] = s.learning.hand_over;
  aj["certified_not_handed_over"] = ho.certified_not_handed_over;
  auto cands = nlohmann::json::array();
  for (const auto& c : ho.candidates)
    cands.push_back({{"t", c.t}, {"weights", to_json(c.weights)}, {"certified", c.certified}, {"installed", c.installed},
                     {"reason", c.reason}, {"residual_ratio", c.residual_ratio}});
  aj["candidates"] = cands;
  aj["updates_rejected"] = ho.rejected;
  aj["rejections_by_reason"] = ho.rejections;
  aj["last_rejection"] = ho.last_reason;
  aj["accepted_at_s"] = ho.accepted_at;
  const auto& h = a.health();
  aj["critic_health"] =
      h.healthy ? nlohmann::json("healthy")
                : nlohmann::json({{"status", "diverged"},
                                  {"at_s", h.diverged_at},
                                  {"reason", h.reason},
                                  {"rejected_updates", h.rejected_updates},
                                  {"fallback", s.learning.health.fallback == HealthSpec::Fallback::Initial
                                                   ? "initial"
                                                   : "last_healthy"}});
  return aj;
}

}  // namespace kairos::agent
