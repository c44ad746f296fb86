#include "kairos/telemetry.hpp"

#include "kairos/graph.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <stdexcept>

namespace kairos {

StreamingHistogram::StreamingHistogram(double resolution, double range)
    : resolution_(resolution), bins_(static_cast<std::size_t>(std::ceil(range / resolution)) + 1, 0) {}

void StreamingHistogram::add(double v) {
  if (!(v >= 0)) v = 0;
  const auto bin = std::min(bins_.size() - 1, static_cast<std::size_t>(v / resolution_));
  ++bins_[bin];
  ++count_;
  max_ = std::max(max_, v);
}

double StreamingHistogram::quantile(double q) const {
  if (count_ == 0) return std::nan("");
  const long target = static_cast<long>(std::ceil(q * static_cast<double>(count_)));
  long seen = 0;
  for (std::size_t b = 0; b < bins_.size(); ++b) {
    seen += bins_[b];
    if (seen >= std::max(1L, target)) return b + 1 == bins_.size() ? max_ : std::min(max_, static_cast<double>(b) * resolution_);
  }
  return max_;
}

std::vector<std::string> telemetry_header(int followers, int n, int m, int basis) {
  std::vector<std::string> h{"t"};
  for (int c = 0; c < n; ++c) h.push_back("x0_" + std::to_string(c));
  for (int i = 1; i <= followers; ++i) {
    const auto id = std::to_string(i);
    for (int c = 0; c < n; ++c) h.push_back("x" + id + "_" + std::to_string(c));
    for (int c = 0; c < m; ++c) h.push_back("uc" + id + "_" + std::to_string(c));
    for (int c = 0; c < m; ++c) h.push_back("ua" + id + "_" + std::to_string(c));
    for (int c = 0; c < m; ++c) h.push_back("w" + id + "_" + std::to_string(c));
    for (int c = 0; c < n; ++c) h.push_back("chi" + id + "_" + std::to_string(c));
    for (int c = 0; c < basis; ++c) h.push_back("W" + id + "_" + std::to_string(c));
    h.push_back("residual" + id);
    h.push_back("sigma" + id);
    h.push_back("handovers" + id);
    h.push_back("cost" + id);
  }
  return h;
}

void append_number(std::string& out, double v) {
  char buf[32];
  if (std::isnan(v)) {
    out += "nan";
    return;
  }
  const auto res = std::to_chars(buf, buf + sizeof buf, v);
  out.append(buf, res.ptr);
}

TelemetryWriter::TelemetryWriter(const std::string& path, int followers, int n, int m, int basis) : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw std::runtime_error("cannot write telemetry to " + path);
  std::string header;
  for (const auto& c : telemetry_header(followers, n, m, basis)) header += (header.empty() ? "" : ",") + c;
  header += '\n';
  std::fputs(header.c_str(), file_);
}

TelemetryWriter::~TelemetryWriter() {
  if (file_) std::fclose(file_);
}

void TelemetryWriter::write(const StepRecord& r) {
  line_.clear();
  append_number(line_, r.t);
  auto vec = [this](const Vec& v) {
    for (Eigen::Index c = 0; c < v.size(); ++c) {
      line_ += ',';
      append_number(line_, v(c));
    }
  };
  vec(r.leader);
  for (const auto& f : r.followers) {
    vec(f.x);
    vec(f.command);
    vec(f.attack);
    vec(f.disturbance);
    vec(f.chi);
    vec(f.weights);
    line_ += ',';
    append_number(line_, f.residual);
    line_ += ',';
    append_number(line_, f.sigma_min);
    line_ += ',';
    line_ += std::to_string(f.handovers);
    line_ += ',';
    append_number(line_, f.cost);
  }
  line_ += '\n';
  if (std::fputs(line_.c_str(), file_) < 0) throw std::runtime_error("write failed: " + path_);
  if (++rows_ % 500 == 0) flush();
}

void TelemetryWriter::flush() {
  if (std::fflush(file_) != 0) throw std::runtime_error("flush failed: " + path_);
}

RunStatistics::RunStatistics(const Scenario& s, double lambda_x)
    : scenario_(s),
      dt_(s.time.dt),
      penalty_(state_penalty(s, lambda_x)),
      cost_(static_cast<std::size_t>(s.followers_count()), 0.0),
      last_state_cost_(cost_.size(), 0.0),
      last_input_cost_(cost_.size(), 0.0),
      first_handover_(cost_.size()),
      cost_at_latest_first_(cost_.size(), 0.0) {}

CostFigures RunStatistics::cost() const {
  CostFigures c;
  c.per_agent = cost_;
  for (double v : cost_) c.total += v;
  for (const auto& h : first_handover_)
    if (h) {
      ++c.agents_handed_over;
      c.latest_first_handover_s = std::max(c.latest_first_handover_s.value_or(*h), *h);
      c.earliest_first_handover_s = std::min(c.earliest_first_handover_s.value_or(*h), *h);
    }
  if (c.latest_first_handover_s) {
    for (std::size_t i = 0; i < cost_.size(); ++i) {
      c.after_handover_per_agent.push_back(cost_[i] - cost_at_latest_first_[i]);
      c.after_handover_total += c.after_handover_per_agent.back();
    }
  }
  return c;
}

void RunStatistics::add(StepRecord& r) {
  // The deadline is judged on the true chi_i, from the plant's states and the
  // true leader: an agent's own chi (the telemetry column) is what it
  // believed, which faults on its inputs can make wrong. Same function and
  // inputs as the agents', so fault-free runs agree bit for bit.
  double chi2 = 0.0, e2 = 0.0;
  shifted_.resize(r.followers.size());
  for (std::size_t i = 0; i < r.followers.size(); ++i) shifted_[i] = r.followers[i].x - scenario_.followers[i].offset;
  for (std::size_t i = 0; i < r.followers.size(); ++i) {
    const auto& f = r.followers[i];
    neighbours_.clear();
    for (int j : scenario_.graph.neighbours(static_cast<int>(i))) neighbours_.push_back(shifted_[static_cast<std::size_t>(j)]);
    const SmallVec chi_i = coordination_error(scenario_.graph, static_cast<int>(i), shifted_[i], neighbours_, r.leader);
    chi2 += chi_i.squaredNorm();
    // J_i: the state term by the trapezoid rule, the held command exactly.
    const double q = penalty_(chi_i);
    if (steps_ > 0) cost_[i] += 0.5 * dt_ * (last_state_cost_[i] + q) + dt_ * last_input_cost_[i];
    last_state_cost_[i] = q;
    last_input_cost_[i] = saturated_utility(f.command, scenario_.control.u_bar, scenario_.control.r);
    r.followers[i].cost = cost_[i];
    e2 += (f.x - r.leader - scenario_.followers[i].offset).squaredNorm();
    for (Eigen::Index l = 0; l < f.command.size(); ++l) {
      const double a = std::abs(f.command(l));
      if (std::isfinite(a)) max_u_ = std::max(max_u_, a);
      if (!(a < scenario_.control.u_bar(l))) bound_held_ = false;
    }
    auto count = [this](const Vec& v) {
      for (Eigen::Index c = 0; c < v.size(); ++c)
        if (!std::isfinite(v(c))) ++nonfinite_;
    };
    count(f.x);
    count(f.command);
    count(f.attack);
    count(f.disturbance);
    // NaN chi and weights: not reported (no command yet in real time, or a forged one), not an error;
    // an agent's weights are finite or its health monitor refused them.
    for (const Vec* v : {&f.chi, &f.weights})
      for (Eigen::Index c = 0; c < v->size(); ++c)
        if (std::isinf((*v)(c))) ++nonfinite_;
    if (std::isinf(f.residual)) ++nonfinite_;  // NaN: no full Bellman window (yet, or again after a resume)
    if (std::isinf(f.sigma_min)) ++nonfinite_;  // NaN: not reported, as chi and weights
  }
  // The latest first hand-over so far: J of every agent at that moment.
  for (std::size_t i = 0; i < r.followers.size(); ++i)
    if (!first_handover_[i] && r.followers[i].handovers > 0) {
      first_handover_[i] = r.t;
      cost_at_latest_first_ = cost_;
    }
  const double chi = std::sqrt(chi2);
  if (steps_ == 0) chi_initial_ = chi;
  chi_final_ = chi;
  e_final_ = std::sqrt(e2);
  if (!(chi <= scenario_.deadline.residual_radius)) last_outside_ = r.t;
  last_t_ = r.t;
  ++steps_;
}

std::optional<double> RunStatistics::entry_time() const {
  if (!last_outside_) return 0.0;
  if (*last_outside_ >= last_t_) return std::nullopt;
  return *last_outside_ + dt_;
}

}  // namespace kairos
