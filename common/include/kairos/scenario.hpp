#pragma once
// A scenario: one YAML file that describes a whole experiment (DESIGN.md §5).
// Every field is validated at load; unknown fields are errors. The reference
// of every field, with its default, is docs/scenario.md.
#include <cstdint>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "kairos/faults.hpp"
#include "kairos/graph.hpp"
#include "kairos/input_model.hpp"
#include "kairos/linalg.hpp"
#include "kairos/signals.hpp"

namespace kairos {

/// A scenario that failed validation: what() reads "FILE: FIELD: what was
/// expected (got ...)".
class ScenarioError : public std::runtime_error {
 public:
  ScenarioError(const std::string& file, const std::string& field, const std::string& message)
      : std::runtime_error(file + ": " + (field.empty() ? std::string() : field + ": ") + message),
        file_(file), field_(field), message_(message) {}
  const std::string& file() const { return file_; }
  const std::string& field() const { return field_; }
  const std::string& message() const { return message_; }

 private:
  std::string file_, field_, message_;
};

/// A malformed command line (e.g. a --set that is not key=value): exit 2, not 1.
class UsageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

struct TimeSpec {
  double dt = 0.01;       ///< Ts, s
  double horizon = 60.0;  ///< s
  long steps() const;     ///< horizon / dt, rounded
};

struct LeaderSpec {
  enum class Model { ForcedOscillator };
  Model model = Model::ForcedOscillator;
  Vec x0;  ///< col(p0, v0)
  // forced_oscillator, per axis l:  v0l' = -stiffness_l p0l - damping_l v0l + amplitude_l cos(frequency_l t + phase_l)
  Vec stiffness, damping, amplitude, frequency, phase;
};

struct DriftSpec {
  enum class Model { PaperPlanar, DampedDoubleIntegrator };
  Model model = Model::PaperPlanar;
  // paper_planar (Section VI), per axis x (l=0), y (l=1):
  //   F_x = -damping_0 v_x + sin_gain_0 sin(sin_freq_0 p_x) + cross_gain sin(p_y v_x / cross_scale)
  //         + forcing_amplitude cos(forcing_frequency_0 t + theta_i) + c_i
  //   F_y = -damping_1 v_y + sin_gain_1 sin(sin_freq_1 p_y) + cross_gain sin(p_x v_y / cross_scale)
  //         + forcing_amplitude sin(forcing_frequency_1 t + theta_i) - c_i
  //   c_i = coupling_gain v_x v_y / (1 + coupling_softening (v_x^2 + v_y^2)),  theta_i = phase_step (i-1)
  // damped_double_integrator: F_l = -damping_l v_l.
  Vec damping;
  Vec sin_gain, sin_freq;
  double cross_gain = 0.05, cross_scale = 8.0;
  double forcing_amplitude = 0.035;
  Vec forcing_frequency;
  double phase_step = 0.7;
  double coupling_gain = 0.02, coupling_softening = 0.20;
};

struct FollowerSpec {
  int id = 0;  ///< 1-based, the paper's i
  Vec offset;  ///< h_i
  Vec x0;      ///< x_i(0), before scaling
  std::optional<DecayingSinusoids> disturbance;  ///< omega_i(t); none = 0
};

/// One actuator FDI signal u_ai(t) on one follower, active on [start, stop).
/// Several attacks on one target add up (eq. input_decomposition).
struct AttackSpec {
  enum class Shape { DecayingSinusoids, Constant, Ramp, Random, Replay };
  int target = 0;  ///< follower id
  Shape shape = Shape::DecayingSinusoids;
  double start = 0.0, stop = std::numeric_limits<double>::infinity();
  DecayingSinusoids signal;  ///< decaying_sinusoids (the paper's)
  Vec value;       ///< constant: u_a = value; ramp: u_a = value + slope (t - start)
  Vec slope;       ///< ramp, per second
  Vec amplitude;   ///< random: u_a uniform in [-amplitude, amplitude], fresh every step
  std::uint64_t seed = 1;  ///< random: the same seed gives the same sequence
  // replay: u_a(t) = gain * u_c,follower(t - delay) of a recorded telemetry.csv
  std::string file;
  int follower = 0;
  double delay = 0.0, gain = 1.0;
  std::vector<Vec> recording;  ///< the recorded u_c rows, one per step of that run
  double recording_dt = 0.0;
  bool active(double t) const { return t >= start - 1e-12 && t < stop - 1e-12; }
};
const char* attack_shape_name(AttackSpec::Shape s);

struct ControlSpec {
  Vec u_bar;       ///< diag of U_bar, m
  Vec r;           ///< diag of R_i, m
  Vec r_neighbour; ///< diag of R_ij, m
};

/// One agent's starting critic carried from an earlier run (critic.initial_from).
struct InitialCritic {
  bool learned = false;  ///< a critic of the learner's basis (learning.learner.basis) is in charge from t = 0
  Vec weights;           ///< in that basis, or the critic's own
  /// "transient_plan": true — the agent plans its transient at its first step
  /// (agent/transient_plan.hpp) and a quadratic_bowl critic sliding on the
  /// planned line is in charge from then on; no weights are carried.
  bool planned_transient = false;
};

struct CriticSpec {
  enum class Basis { Gaussian, GaussianBowl, Quadratic, QuadraticBowl };
  Basis basis = Basis::Gaussian;
  Vec normalisation;  ///< chi_bar = chi ./ normalisation, n
  Mat centres;        ///< K x n (gaussian bases)
  Vec widths;         ///< K (gaussian bases)
  Vec initial_weights;  ///< K
  /// critic.initial_from: a run directory (its summary.json) or a JSON file
  /// with the same `agents` records; each agent starts from the critic that
  /// was in charge there at the end. Empty: every agent starts from initial_weights.
  std::string initial_from;
  std::vector<InitialCritic> initial_critics;  ///< per follower, from initial_from
  int size() const;     ///< number of basis functions K
};

struct CostSpec {
  Vec q;                 ///< diag of Q_i, n
  double kappa1 = 1.0;   ///< kappa_i1
  double kappa2 = 1.0;   ///< kappa_i2
  std::optional<double> lambda_x;  ///< none = synthesised from the deadline
  double attenuation = 5.0;  ///< gamma_i
  Vec t_self;            ///< diag of T_ii, dim(varpi_i) = m (omega) + m (u_a)
  Vec t_neighbour;       ///< diag of T_ij
};

struct ReplaySpec {
  enum class Selection { Fifo, First, Informative };
  double period = 0.05;
  double start = 0.0;
  double stop = 8.0;
  int capacity = 80;
  Selection selection = Selection::Fifo;
  double informativity_threshold = 1e-9;  ///< sigma_min above this counts as informative
};

struct CriticIntegratorSpec {
  enum class Scheme { Proximal, Euler };
  Scheme scheme = Scheme::Proximal;
  std::optional<double> alpha;  ///< fixed alpha_c; none = synthesised from T_W and sigma_min
  double alpha_cap = 1e4;       ///< alpha_c is never larger than this
  int newton_iterations = 12;
};

struct ExcitationSpec {
  enum class Kind { None, Sines };
  Kind kind = Kind::None;
  double amplitude = 0.0;   ///< added to the tanh argument, so |u| < U_bar still holds
  Vec frequencies;          ///< rad/s
  double stop = 8.0;        ///< s
};

struct HealthSpec {
  enum class Fallback { LastHealthy, Initial };
  double max_weight_norm = 1e6;
  double max_residual = 1e9;
  Fallback fallback = Fallback::LastHealthy;
};

struct CertificationSpec {
  bool enabled = true;             ///< false: every candidate is handed over (ablation only)
  double period = 1.0;             ///< s between hand-over attempts
  double radius_min = 1.0;         ///< ||chi|| below which the bowl and decrease checks do not apply
  double residual_tolerance = 0.2; ///< rms(delta/mu) <= this * rms(rho/mu)
  double decrease_fraction = 0.9;  ///< share of recent windows along which V must fall
  double recent = 2.0;             ///< s of closed-loop history the decrease check reads
  double policy_trust = 0.1;       ///< max |u_new - u_now| / u_bar on that history
  // When and on what the attempts run (defaults: every period once the stack is full).
  double start = 0.0;              ///< s: no attempt before this time
  double stop = std::numeric_limits<double>::infinity();  ///< s: no attempt after this time
  double ready_saturation = 1.0;   ///< attempt only when max |u_l|/u_bar_l < this over `recent` (1: always)
  double unsaturated = 1.0;        ///< least squares: use windows with every |u_l|/u_bar_l < this (1: all)
  double min_informativity = 0.0;  ///< least squares: inverse condition number of the used windows > this
  // Checks for the structured quadratic (quadratic_bowl) learner; 0 / off = not checked.
  double gain_margin = 0.0;        ///< c is capped so that Ts |d(G mu)/d chi_v| <= gain_margin (0: no cap)
  double position_feedback = 0.0;  ///< b >= this * 2 sqrt(a c)
  double damping = 0.0;            ///< the linearised closed loop's damping ratio >= this, at the recent loop's least G (0: off)
  /// least squares, a learned critic in charge: a candidate refused by the closed-loop or improvement
  /// checks is tried again as W + 2^-h (candidate - W), h = 1 .. step_back (0: off)
  int step_back = 0;
  double command_limit = 0.0;      ///< the candidate's command on the recent loop within this * u_bar (0: off)
  bool predicted_decrease = false; ///< the candidate's value falls on average along the recent windows under its own policy
  /// least squares: the candidate's policy, evaluated on the same windows,
  /// has a value no higher than the policy in charge on the recent states
  /// (the policy-improvement inequality, checked on data)
  bool improvement = false;
};

/// The learner critic of certified off-policy learning and how it is fitted.
struct LearnerSpec {
  enum class Evaluation { GradientFlow, LeastSquares };
  /// The learner's basis; nullopt = the critic's own (the learner starts
  /// from the critic's weights). A quadratic_bowl learner beside another
  /// critic basis hands over a critic of its own basis.
  std::optional<CriticSpec::Basis> basis;
  Vec initial_weights;  ///< with a separate basis: where the gradient flow starts
  /// gradient_flow: the paper's two-power update on the off-policy residuals,
  /// every step; least_squares: at every attempt, a weighted batch least-
  /// squares evaluation of the policy in charge on the stored windows, then
  /// the greedy policy of the fitted value as the candidate (one policy-
  /// iteration step).
  Evaluation evaluation = Evaluation::GradientFlow;
};

struct LearningSpec {
  enum class Method { Paper, CertifiedOffPolicy };
  bool enabled = true;
  Method method = Method::Paper;
  bool compensate_neighbours = true;  ///< off-policy: remove the neighbours' inputs too
  CertificationSpec certification;
  LearnerSpec learner;
  /// false: learn, certify and log candidates as with hand-overs, but never
  /// hand one over (the control run for "learning helped").
  bool hand_over = true;
  double window = 0.25;  ///< T_i
  double gamma1 = 0.65, gamma2 = 1.70;
  double k1 = 1.20, k2 = 0.18, k1_replay = 1.20, k2_replay = 0.18;
  ReplaySpec replay;
  CriticIntegratorSpec integrator;
  ExcitationSpec excitation;
  HealthSpec health;
};

struct DeadlineSpec {
  double t_p = 20.0;                ///< the assigned deadline T_p
  std::optional<double> informativity_bound;  ///< bar T_E; none = replay.stop
  double allocation = 0.5;          ///< vartheta_T: T_W = vartheta_T (T_p - bar T_E - T_max)
  double theta_w = 0.5, theta_j = 0.5;
  double residual_radius = 1.0;     ///< ||chi|| radius that judges the deadline
  /// ||e|| the user accepts; when set, residual_radius = formation_tolerance * sigma_min(H)
  /// (||e|| <= ||chi|| / sigma_min(H), so ||chi|| <= radius guarantees it).
  std::optional<double> formation_tolerance;
  double value_bound = 1.0;         ///< bar c_i: V* <= bar c_i ||chi||^2
  double value_rate_bound = 1000.0; ///< L_{dV_i}: |dV*/dt| <= L
  double operating_radius = 50.0;   ///< r_Omega_i: ||chi_i|| on the operating region
};

struct Scenario {
  std::string name;
  std::string source;  ///< the file it came from
  int n = 4, m = 2;    ///< state and input dimension, n = 2m
  TimeSpec time;
  Graph graph{Mat::Zero(1, 1), Vec::Zero(1)};
  LeaderSpec leader;
  DriftSpec drift;
  InputModelSpec input_matrix;        ///< g_i
  InputModelSpec disturbance_matrix;  ///< d_i
  std::vector<FollowerSpec> followers;  ///< sorted by id, ids 1..N
  std::vector<AttackSpec> attacks;
  ControlSpec control;
  CriticSpec critic;
  CostSpec cost;
  LearningSpec learning;
  DeadlineSpec deadline;
  BusSpec bus;
  FaultSpec faults;
  /// security: enabled -> every process joins the bus with DDS-Security
  /// (docs/security.md); kairos-sim then refuses spoofing as the bus would.
  bool security = false;

  /// kairos-attacker takes part: actuator attacks or spoofing.
  bool has_attacker() const { return !attacks.empty() || !faults.spoof.empty(); }
  int followers_count() const { return static_cast<int>(followers.size()); }
  /// The learner's basis spec (the critic's when it has none of its own).
  CriticSpec learner_critic() const;
  /// True when the learner's basis differs from the critic's.
  bool separate_learner() const;
  /// Weights per agent in telemetry and in the command message: the
  /// critic's, then (separate learner) the learned critic's in charge.
  int weight_columns() const;
  /// x_i(0) = x0(0) + h_i + scale (x_i(0) - x0(0) - h_i).
  Vec scaled_initial_state(int index, double scale) const;
};

/// A `--set key=value` override: a dotted path (sequence indices are numbers,
/// e.g. followers.0.x0) and a YAML value.
struct Override {
  std::string path;
  std::string value;
};
/// Parses "key=value"; throws UsageError on a malformed one.
Override parse_override(const std::string& text);

/// Loads and validates a scenario. Throws ScenarioError.
Scenario load_scenario(const std::string& path, const std::vector<Override>& overrides = {});
/// The same from YAML text (`source` names it in errors).
Scenario load_scenario_text(const std::string& yaml, const std::string& source,
                            const std::vector<Override>& overrides = {});

/// The YAML text after overrides, as loaded (written to a run directory as
/// the resolved scenario, so that a run can be repeated exactly): with no
/// override and no recorded attack named relative to the file, the file's own
/// text, comments and all; otherwise the tree emitted again, with such files
/// made absolute. Either way under a first line naming the file.
std::string resolved_scenario_yaml(const std::string& path, const std::vector<Override>& overrides);
/// A scenario and its resolved YAML text (as resolved_scenario_yaml), from
/// one read and one parse of the file.
struct ResolvedScenario {
  Scenario scenario;
  std::string yaml;
};
ResolvedScenario load_resolved_scenario(const std::string& path, const std::vector<Override>& overrides);
/// The same for each of `seeds` (faults.seed set last), from one parse of the
/// file: a Monte Carlo over many seeds reads and parses its scenario once.
std::vector<std::string> resolved_scenario_yaml_per_seed(const std::string& path, const std::vector<Override>& overrides,
                                                         const std::vector<std::uint64_t>& seeds);

}  // namespace kairos
