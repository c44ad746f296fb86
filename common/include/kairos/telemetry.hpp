#pragma once
// One row a step of a run (DESIGN.md §6): what the plant measured, what every
// agent computed, what the attacker and the world injected. Written as CSV
// with a header; numbers in the shortest form that reads back to the same
// double, so two runs can be compared value for value.
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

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
};

struct StepRecord {
  long k = 0;
  double t = 0.0;
  Vec leader;  ///< x_0(k)
  std::vector<FollowerRecord> followers;
};

/// Column names: t, leader x0_*, then per follower i: x_i_*, uc_i_*, ua_i_*,
/// w_i_* (disturbance), chi_i_*, W_i_*, residual_i, sigma_i, handovers_i.
std::vector<std::string> telemetry_header(int followers, int n, int m, int basis);

/// Appends `value` in shortest round-trip form.
void append_number(std::string& out, double value);

class TelemetryWriter {
 public:
  /// Creates (truncates) the file and writes the header; throws std::runtime_error
  /// naming the path when it cannot.
  TelemetryWriter(const std::string& path, int followers, int n, int m, int basis);
  ~TelemetryWriter();
  TelemetryWriter(const TelemetryWriter&) = delete;
  TelemetryWriter& operator=(const TelemetryWriter&) = delete;

  void write(const StepRecord& record);
  /// Flushes to the OS (done every few hundred rows, so a crash loses little).
  void flush();

 private:
  std::string path_;
  std::FILE* file_ = nullptr;
  std::string line_;
  long rows_ = 0;
};

/// The signal figures of summary.json, accumulated step by step in constant
/// memory (a run of any length).
class RunStatistics {
 public:
  RunStatistics(const Scenario& scenario);
  void add(const StepRecord& record);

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
};

}  // namespace kairos
