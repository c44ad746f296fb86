#pragma once
// One row a step of a run (DESIGN.md §6): what the plant measured, what every
// agent computed, what the attacker and the world injected. Written as CSV
// with a header; numbers in the shortest form that reads back to the same
// double, so two runs can be compared value for value.
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "kairos/cost.hpp"
#include "kairos/linalg.hpp"
#include "kairos/scenario.hpp"

namespace kairos {

/// Percentiles of a stream of non-negative values in constant memory: bins of
/// `resolution` up to `range`, one overflow bin (reported as the maximum).
class StreamingHistogram {
 public:
  StreamingHistogram(double resolution, double range);
  void add(double v);
  long count() const { return count_; }
  double max() const { return max_; }
  /// The q-quantile (0..1): the lower edge of its bin (exact for integer data
  /// with resolution 1); NaN when empty.
  double quantile(double q) const;

 private:
  double resolution_;
  std::vector<long> bins_;
  long count_ = 0;
  double max_ = 0.0;
};

struct FollowerRecord {
  Vec x;            ///< x_i(k)
  Vec command;      ///< u_ci(k)
  Vec attack;       ///< u_ai(k)
  Vec disturbance;  ///< omega_i(t_k)
  Vec chi;          ///< chi_i(k)
  Vec weights;      ///< W_i,k
  double residual = 0.0;
  double sigma_min = 0.0;
  long handovers = 0;  ///< certified hand-overs accepted so far
  double cost = 0.0;   ///< J_i(t_k) = int_0^t_k Q_ii(chi_i) + U(u_i) dt, filled by RunStatistics::add
};

struct StepRecord {
  long k = 0;
  double t = 0.0;
  Vec leader;  ///< x_0(k)
  std::vector<FollowerRecord> followers;
};

/// Column names: t, leader x0_*, then per follower i: x_i_*, uc_i_*, ua_i_*,
/// w_i_* (disturbance), chi_i_*, W_i_*, residual_i, sigma_i, handovers_i, cost_i.
std::vector<std::string> telemetry_header(int followers, int n, int m, int basis);

/// Appends `value` in shortest round-trip form.
void append_number(std::string& out, double value);

/// telemetry.csv: a header, then one row per write(). Rows are formatted and
/// written by a thread of the writer's own, off the caller's step path (a
/// plant's period, a simulation's loop); write() only copies the record's
/// numbers into a reused row, takes a lock once in 64 rows to hand them over,
/// and waits only when 4096 rows are queued. A write error is thrown by a
/// later write() (at the next hand-over), flush() or close().
class TelemetryWriter {
 public:
  /// Creates (truncates) the file and writes the header; throws std::runtime_error
  /// naming the path when it cannot.
  TelemetryWriter(const std::string& path, int followers, int n, int m, int basis);
  /// Writes what is queued; an error then is logged to stderr, not thrown
  /// (call close() to see it).
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;

  /// Queues the record's row; throws std::logic_error when its sizes do not
  /// fit the header (followers, n, m, basis).
  void write(const StepRecord& record);
  /// Waits until every row written so far is in the file and flushed to the
  /// OS (the thread also flushes every 500 rows, so a crash loses little).
  void flush();
  /// flush(), then closes the file; throws what went wrong.
  void close();

 private:
  struct Queue;
  void write_rows();
  std::string path_;
  int followers_, n_, m_, basis_;
  std::FILE* file_ = nullptr;
  std::unique_ptr<Queue> queue_;
};

/// The agents' cost J_i of a run so far, and where hand-overs began.
struct CostFigures {
  double total = 0.0;               ///< sum_i J_i(t)
  std::vector<double> per_agent;    ///< J_i(t)
  /// The latest of the agents' first accepted hand-overs (t_L), when any agent
  /// had one, with J over [t_L, t] summed and per agent, and how many agents
  /// had handed over by then.
  std::optional<double> latest_first_handover_s, earliest_first_handover_s;
  double after_handover_total = 0.0;
  std::vector<double> after_handover_per_agent;
  int agents_handed_over = 0;
};

/// The signal figures of summary.json, accumulated step by step in constant
/// memory (a run of any length).
class RunStatistics {
 public:
  /// `lambda_x`: the deadline design's two-power weight (Q_ii of the cost).
  RunStatistics(const Scenario& scenario, double lambda_x);
  /// Accumulates the record's figures and writes its cost columns
  /// (FollowerRecord::cost, cumulative): J_i(t_k+1) = J_i(t_k) +
  /// Ts/2 (Q_ii(chi_i(k)) + Q_ii(chi_i(k+1))) + Ts U(u_i(k)) on the true chi
  /// (trapezoid for the state term, exact for the held command).
  void add(StepRecord& record);
  CostFigures cost() const;

  long steps() const { return steps_; }
  double chi_norm_initial() const { return chi_initial_; }
  double chi_norm_final() const { return chi_final_; }
  double formation_error_final() const { return e_final_; }
  /// First time after which ||chi(t)|| <= residual_radius holds to the end.
  std::optional<double> entry_time() const;
  double max_abs_command() const { return max_u_; }
  long nonfinite_values() const { return nonfinite_; }
  /// True when every step's command had |u_l| < u_bar_l.
  bool command_bound_held() const { return bound_held_; }

 private:
  const Scenario& scenario_;
  long steps_ = 0;
  double chi_initial_ = 0, chi_final_ = 0, e_final_ = 0, max_u_ = 0;
  long nonfinite_ = 0;
  bool bound_held_ = true;
  std::optional<double> last_outside_;  ///< time of the last step with ||chi|| > radius
  double last_t_ = 0.0;
  double dt_ = 0.0;
  StatePenalty penalty_;
  std::vector<double> cost_, last_state_cost_, last_input_cost_;
  std::vector<SmallVec> shifted_, neighbours_;  ///< per-step buffers (x_i - h_i, and one agent's neighbours')
  std::vector<std::optional<double>> first_handover_;      ///< per agent: its first hand-over time
  std::vector<double> cost_at_latest_first_;               ///< J_i at the latest first hand-over so far
};

}  // namespace kairos
