// FollowerController::checkpoint / restore: the agent's learned state as JSON.
#include <limits>
#include <stdexcept>

#include "kairos/agent/follower.hpp"
#include "kairos/json_values.hpp"

namespace kairos::agent {
namespace {

using nlohmann::json;

json vec(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
Vec vec(const json& j, Eigen::Index size, const char* what) {
  const auto v = j.get<std::vector<double>>();
  if (size >= 0 && static_cast<Eigen::Index>(v.size()) != size)
    throw std::invalid_argument(std::string("checkpoint: ") + what + " has " + std::to_string(v.size()) +
                                " entries, this scenario needs " + std::to_string(size));
  return Eigen::Map<const Vec>(v.data(), static_cast<Eigen::Index>(v.size()));
}
TransientObserver::State transient_state(const json& tj) {
  TransientObserver::State ts;
  ts.chi_p0 = vec(tj.at("chi_p0"), -1, "transient chi_p0");
  ts.chi0_norm = tj.at("chi0_norm").get<double>();
  ts.sum_pv = tj.at("sum_pv").get<double>();
  ts.sum_pp = tj.at("sum_pp").get<double>();
  ts.samples = tj.at("samples").get<long>();
  ts.entered = tj.at("entered").get<bool>();
  return ts;
}
json mat(const Mat& m) {
  json rows = json::array();
  for (Eigen::Index r = 0; r < m.rows(); ++r) rows.push_back(vec(m.row(r).transpose()));
  return rows;
}
Mat mat(const json& j, Eigen::Index rows, Eigen::Index cols, const char* what) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != rows)
    throw std::invalid_argument(std::string("checkpoint: ") + what + " has the wrong number of rows");
  Mat m(rows, cols);
  for (Eigen::Index r = 0; r < rows; ++r) m.row(r) = vec(j[static_cast<std::size_t>(r)], cols, what).transpose();
  return m;
}
json point(const WindowPoint& p) {
  return {{"chi", vec(p.chi)}, {"command", vec(p.command)}, {"gain", vec(p.input_gain)}, {"drive", vec(p.neighbour_drive)}};
}
WindowPoint point(const json& j) {
  return {vec(j.at("chi"), -1, "chi"), vec(j.at("command"), -1, "command"), vec(j.at("gain"), -1, "gain"),
          vec(j.at("drive"), -1, "drive")};
}

}  // namespace

long FollowerController::learned_events() const {
  return replay_.stored() + static_cast<long>(windows_.size()) + handovers_.accepted + handovers_.rejected;
}

json FollowerController::checkpoint(long step) const {
  json j;
  j["kairos_checkpoint"] = 1;
  j["follower"] = index_ + 1;
  j["step"] = step;
  j["basis_size"] = basis_.size();
  j["weights"] = vec(weights_);
  j["learner"] = vec(learner_);
  j["last_command"] = vec(last_command_);
  j["learning"] = learning_;
  j["sigma_min"] = sigma_min_;
  j["alpha_c"] = alpha_c_;
  j["informativity_time"] = informativity_time_ ? json(*informativity_time_) : json(nullptr);
  j["informativity_after"] = {{"sigma_min_at", number_or_null(sigma_min_at_informativity_)},
                              {"sigma_min_lowest", number_or_null(sigma_min_lowest_after_)},
                              {"lost_at", informativity_lost_at_ ? json(*informativity_lost_at_) : json(nullptr)}};
  j["health"] = {{"healthy", health_.healthy}, {"diverged_at", health_.diverged_at}, {"reason", health_.reason},
                 {"rejected_updates", health_.rejected_updates}};
  json replay = json::array();
  for (const auto& smp : replay_.samples()) replay.push_back({{"delta_phi", vec(smp.delta_phi)}, {"rho", smp.rho}, {"time", smp.time}});
  j["replay_stack"] = replay;
  j["replay_stored"] = replay_.stored();
  j["window"] = {{"phi", mat(window_.phi_ring())}, {"cost", vec(window_.cost_ring())}, {"head", window_.head()},
                 {"count", window_.count()}};
  json pts = json::array();
  for (const auto& p : window_points_) pts.push_back(point(p));
  j["window_points"] = pts;
  json wins = json::array();
  for (const auto& w : windows_) {
    json one = json::array();
    for (const auto& p : w) one.push_back(point(p));
    wins.push_back(one);
  }
  j["off_policy_windows"] = wins;
  json smps = json::array();
  for (const auto& smp : samples_) smps.push_back({{"delta_psi", vec(smp.delta_psi)}, {"rho", smp.rho}});
  j["off_policy_samples"] = smps;
  json recent = json::array();
  for (const auto& c : recent_chi_) recent.push_back(vec(c));
  j["recent_chi"] = recent;
  json recent_u = json::array(), recent_g = json::array();
  for (const auto& u : recent_command_) recent_u.push_back(vec(u));
  for (const auto& g : recent_gain_) recent_g.push_back(vec(g));
  j["recent_command"] = recent_u;
  j["recent_gain"] = recent_g;
  j["learned_in_charge"] = charge_learned_;
  j["learned_weights"] = vec(learned_weights_);
  const auto ts = transient_.state();
  j["transient"] = {{"planned_slope", planned_slope_ ? json(*planned_slope_) : json(nullptr)},
                    {"chi_p0", vec(ts.chi_p0)}, {"chi0_norm", ts.chi0_norm}, {"sum_pv", ts.sum_pv},
                    {"sum_pp", ts.sum_pp}, {"samples", ts.samples}, {"entered", ts.entered}};

  json cands = json::array();
  for (const auto& c : handovers_.candidates)
    cands.push_back({{"t", c.t}, {"weights", vec(c.weights)}, {"certified", c.certified}, {"installed", c.installed},
                     {"reason", c.reason}, {"residual_ratio", c.residual_ratio}});
  j["pending"] = pending_ ? point(*pending_) : json(nullptr);
  json gains = json::array();
  for (const auto& g : previous_neighbour_gains_) gains.push_back(vec(g));
  j["previous_neighbour_gains"] = gains;
  j["handovers"] = {{"accepted", handovers_.accepted}, {"rejected", handovers_.rejected},
                    {"rejections", handovers_.rejections}, {"last_reason", handovers_.last_reason},
                    {"accepted_at", handovers_.accepted_at},
                    {"certified_not_handed_over", handovers_.certified_not_handed_over},
                    {"candidates", cands}};
  return j;
}

void FollowerController::restore(const json& j, bool contiguous) {
  try {
    if (j.value("kairos_checkpoint", 0) != 1) throw std::invalid_argument("checkpoint: not a Kairos checkpoint (schema 1)");
    if (j.at("follower").get<int>() != index_ + 1)
      throw std::invalid_argument("checkpoint: it is follower " + std::to_string(j.at("follower").get<int>()) + "'s, not " +
                                  std::to_string(index_ + 1) + "'s");
    const Eigen::Index K = basis_.size(), KL = learner_basis_.size(), n = scenario_.n, m = scenario_.m;
    if (j.at("basis_size").get<int>() != K) throw std::invalid_argument("checkpoint: a critic of another basis size");
    weights_ = vec(j.at("weights"), K, "weights");
    learner_ = vec(j.at("learner"), KL, "learner");
    charge_learned_ = j.at("learned_in_charge").get<bool>();
    learned_weights_ = vec(j.at("learned_weights"), charge_learned_ ? KL : -1, "learned weights");
    if (j.contains("transient")) {  // absent in checkpoints of older versions
      const auto& tj = j.at("transient");
      planned_slope_ = tj.at("planned_slope").is_null() ? std::nullopt : std::optional<double>(tj.at("planned_slope").get<double>());
      transient_.restore(transient_state(tj));
    }
    last_command_ = vec(j.at("last_command"), m, "last_command");
    learning_ = j.at("learning").get<bool>();
    sigma_min_ = j.at("sigma_min").get<double>();
    alpha_c_ = j.at("alpha_c").get<double>();
    informativity_time_ = j.at("informativity_time").is_null() ? std::nullopt
                                                               : std::optional<double>(j.at("informativity_time").get<double>());
    if (j.contains("informativity_after")) {  // absent in checkpoints of older versions
      const auto& a = j.at("informativity_after");
      const double nan = std::numeric_limits<double>::quiet_NaN();
      sigma_min_at_informativity_ = a.at("sigma_min_at").is_null() ? nan : a.at("sigma_min_at").get<double>();
      sigma_min_lowest_after_ = a.at("sigma_min_lowest").is_null() ? nan : a.at("sigma_min_lowest").get<double>();
      informativity_lost_at_ = a.at("lost_at").is_null() ? std::nullopt : std::optional<double>(a.at("lost_at").get<double>());
    }
    const auto& h = j.at("health");
    health_ = {h.at("healthy").get<bool>(), h.at("diverged_at").get<double>(), h.at("reason").get<std::string>(),
               h.at("rejected_updates").get<int>()};
    std::vector<ReplaySample> replay;
    for (const auto& smp : j.at("replay_stack"))
      replay.push_back({vec(smp.at("delta_phi"), K, "replay sample"), smp.at("rho").get<double>(), smp.at("time").get<double>()});
    replay_.restore(std::move(replay));
    const auto& w = j.at("window");
    window_.restore(mat(w.at("phi"), K, window_.window_steps() + 1, "window"), vec(w.at("cost"), window_.window_steps() + 1, "window cost"),
                    w.at("head").get<int>(), w.at("count").get<int>());
    window_points_.clear();
    for (const auto& p : j.at("window_points")) window_points_.push_back(point(p));
    windows_.clear();
    for (const auto& one : j.at("off_policy_windows")) {
      std::vector<WindowPoint> pts;
      for (const auto& p : one) pts.push_back(point(p));
      windows_.push_back(std::move(pts));
    }
    samples_.clear();
    for (const auto& smp : j.at("off_policy_samples")) samples_.push_back({vec(smp.at("delta_psi"), KL, "off-policy sample"), smp.at("rho").get<double>()});
    recent_chi_.clear();
    for (const auto& c : j.at("recent_chi")) recent_chi_.push_back(vec(c, n, "recent chi"));
    recent_command_.clear();
    for (const auto& u : j.at("recent_command")) recent_command_.push_back(vec(u, m, "recent command"));
    recent_gain_.clear();
    for (const auto& g : j.at("recent_gain")) recent_gain_.push_back(vec(g, m, "recent gain"));
    if (recent_command_.size() != recent_chi_.size() || recent_gain_.size() != recent_chi_.size())
      throw std::invalid_argument("checkpoint: the recent closed-loop histories differ in length");
    pending_ = j.at("pending").is_null() ? std::nullopt : std::optional<WindowPoint>(point(j.at("pending")));
    previous_neighbour_gains_.clear();
    for (const auto& g : j.at("previous_neighbour_gains")) previous_neighbour_gains_.push_back(vec(g, m, "neighbour gain"));
    const auto& ho = j.at("handovers");
    handovers_.accepted = ho.at("accepted").get<long>();
    handovers_.rejected = ho.at("rejected").get<long>();
    handovers_.rejections = ho.at("rejections").get<std::map<std::string, long>>();
    handovers_.last_reason = ho.at("last_reason").get<std::string>();
    handovers_.accepted_at = ho.at("accepted_at").get<std::vector<double>>();
    handovers_.certified_not_handed_over = ho.at("certified_not_handed_over").get<long>();
    handovers_.candidates.clear();
    for (const auto& c : ho.at("candidates"))
      handovers_.candidates.push_back({c.at("t").get<double>(), vec(c.at("weights"), -1, "candidate"),
                                       c.at("certified").get<bool>(), c.at("installed").get<bool>(),
                                       c.at("reason").get<std::string>(), c.at("residual_ratio").get<double>()});
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("checkpoint: malformed (") + e.what() + ")");
  }
  if (!contiguous) discontinuity();
}

void FollowerController::discontinuity() {
  window_.clear();
  window_points_.clear();
  pending_.reset();
  recent_chi_.clear();
  recent_command_.clear();
  recent_gain_.clear();
}

}  // namespace kairos::agent
