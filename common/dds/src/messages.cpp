#include "kairos/dds/messages.hpp"

#include <cmath>
#include <limits>


namespace kairos::dds {
namespace {

// The checks' conditions. A valid sample (nearly every one) is accepted on
// these alone; the messages below are built only for a failing one and
// report the first failure in the order the checks run.
bool finite_sized(const std::vector<double>& v, std::size_t size) {
  if (v.size() != size) return false;
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}
bool all_within(const std::vector<double>& v, double bound) {
  for (double x : v)
    if (!(std::abs(x) <= bound)) return false;
  return true;
}
bool all_inside_u_bar(const std::vector<double>& u, const Scenario& s) {
  if (u.size() != static_cast<std::size_t>(s.m)) return true;  // the size is finite_sized's to refuse
  for (std::size_t l = 0; l < u.size(); ++l)
    if (!(std::abs(u[l]) < s.control.u_bar(static_cast<Eigen::Index>(l)))) return false;
  return true;
}
bool all_positive(const std::vector<double>& v) {
  for (double x : v)
    if (!(x > 0)) return false;
  return true;
}
bool stamp_ok(const kairos::msg::StepStamp& st, const Scenario& s, unsigned long long run_id) {
  if (st.run_id() != run_id || st.step() < 0 || st.step() > s.time.steps()) return false;
  const double expected = static_cast<double>(st.step()) * s.time.dt;
  return std::isfinite(st.t()) && !(std::abs(st.t() - expected) > 1e-9 * std::max(1.0, expected));
}

std::string finite_of_size(const std::vector<double>& v, std::size_t size, const char* what) {
  if (v.size() != size)
    return std::string("wrong size: ") + what + " has " + std::to_string(v.size()) + " entries, expected " + std::to_string(size);
  for (std::size_t k = 0; k < v.size(); ++k)
    if (!std::isfinite(v[k])) return std::string("not finite: ") + what + "[" + std::to_string(k) + "] is " + std::to_string(v[k]);
  return {};
}

std::string within(const std::vector<double>& v, double bound, const char* what) {
  for (std::size_t k = 0; k < v.size(); ++k)
    if (!(std::abs(v[k]) <= bound))
      return std::string("out of range: ") + what + "[" + std::to_string(k) + "] = " + std::to_string(v[k]) +
             " exceeds the bus bound " + std::to_string(bound);
  return {};
}

std::string inside_u_bar(const std::vector<double>& u, const Scenario& s, const char* what) {
  if (u.size() != static_cast<std::size_t>(s.m)) return {};
  for (std::size_t l = 0; l < u.size(); ++l)
    if (!(std::abs(u[l]) < s.control.u_bar(static_cast<Eigen::Index>(l))))
      return std::string("out of range: ") + what + "[" + std::to_string(l) + "] = " + std::to_string(u[l]) +
             " is outside (-u_bar, u_bar)";
  return {};
}

std::string positive_entries(const std::vector<double>& v, const char* what) {
  for (std::size_t k = 0; k < v.size(); ++k)
    if (!(v[k] > 0)) return std::string("out of range: ") + what + "[" + std::to_string(k) + "] = " + std::to_string(v[k]) + " is not > 0";
  return {};
}

// A check's message, returned from the enclosing check when it is not empty.
// The checks run in order and the first failure is the message; on a valid
// sample each costs an empty string (a list of the checks' strings, copied,
// was a quarter of a link's cost in kairos-sim).
#define KAIROS_RETURN_IF_ERROR(check)        \
  do {                                       \
    if (std::string e = (check); !e.empty()) \
      return e;                              \
  } while (false)

std::string check_source(int got, int expected) {
  if (got != expected) return "wrong source: follower " + std::to_string(got) + ", expected " + std::to_string(expected);
  return {};
}

void corrupt_vector(std::vector<double>& v, BusFault::Corruption c, double bound) {
  if (v.empty()) return;
  switch (c) {
    case BusFault::Corruption::NaN: v[0] = std::numeric_limits<double>::quiet_NaN(); break;
    case BusFault::Corruption::PosInf: v[0] = std::numeric_limits<double>::infinity(); break;
    case BusFault::Corruption::NegInf: v[0] = -std::numeric_limits<double>::infinity(); break;
    case BusFault::Corruption::OutOfRange: v[0] = 10.0 * bound; break;
    default: break;
  }
}

void corrupt_stamp(kairos::msg::StepStamp& st, BusFault::Corruption c, const Scenario& s) {
  if (c == BusFault::Corruption::WrongStep) {  // a sample from three steps ahead
    st.step(st.step() + 3);
    st.t(static_cast<double>(st.step()) * s.time.dt);
  }
  if (c == BusFault::Corruption::WrongRun) st.run_id(st.run_id() ^ 0x5A5AULL);
}

uint16_t other_follower(uint16_t f, const Scenario& s) {
  return static_cast<uint16_t>(f % s.followers_count() + 1 == f ? f + 1 : f % s.followers_count() + 1);
}

}  // namespace

std::vector<double> to_std(const Vec& v) { return std::vector<double>(v.data(), v.data() + v.size()); }
Vec to_vec(const std::vector<double>& v) {
  return Eigen::Map<const Vec>(v.data(), static_cast<Eigen::Index>(v.size()));
}
SmallVec to_small(const std::vector<double>& v) {
  if (v.size() > static_cast<std::size_t>(kMaxStateDim))
    throw std::invalid_argument("a vector of " + std::to_string(v.size()) + " entries where at most " +
                                std::to_string(kMaxStateDim) + " are possible");
  return Eigen::Map<const Vec>(v.data(), static_cast<Eigen::Index>(v.size()));
}

kairos::msg::StepStamp stamp(unsigned long long run_id, long step, double t) {
  kairos::msg::StepStamp s;
  s.run_id(run_id);
  s.step(step);
  s.t(t);
  return s;
}

std::string reason_key(const std::string& why) {
  const auto colon = why.find(": ");
  return colon == std::string::npos ? why : why.substr(0, colon);
}

std::string check_stamp(const kairos::msg::StepStamp& st, const Scenario& s, unsigned long long run_id) {
  if (st.run_id() != run_id) return "wrong run: run id " + std::to_string(st.run_id()) + ", expected " + std::to_string(run_id);
  if (st.step() < 0 || st.step() > s.time.steps()) return "bad stamp: step " + std::to_string(st.step()) + " is outside the run";
  const double expected = static_cast<double>(st.step()) * s.time.dt;
  if (!std::isfinite(st.t()) || std::abs(st.t() - expected) > 1e-9 * std::max(1.0, expected))
    return "bad stamp: t = " + std::to_string(st.t()) + " does not match step " + std::to_string(st.step());
  return {};
}

std::string check_state(const kairos::msg::State& m, const Scenario& s, unsigned long long run_id, int f) {
  if (stamp_ok(m.stamp(), s, run_id) && m.follower() == f && finite_sized(m.x(), static_cast<std::size_t>(s.n)) &&
      all_within(m.x(), s.bus.state_bound))
    return {};
  KAIROS_RETURN_IF_ERROR(check_stamp(m.stamp(), s, run_id));
  KAIROS_RETURN_IF_ERROR(check_source(m.follower(), f));
  KAIROS_RETURN_IF_ERROR(finite_of_size(m.x(), static_cast<std::size_t>(s.n), "x"));
  return within(m.x(), s.bus.state_bound, "x");
}

std::string check_leader(const kairos::msg::LeaderState& m, const Scenario& s, unsigned long long run_id) {
  if (stamp_ok(m.stamp(), s, run_id) && finite_sized(m.x(), static_cast<std::size_t>(s.n)) &&
      all_within(m.x(), s.bus.state_bound))
    return {};
  KAIROS_RETURN_IF_ERROR(check_stamp(m.stamp(), s, run_id));
  KAIROS_RETURN_IF_ERROR(finite_of_size(m.x(), static_cast<std::size_t>(s.n), "x0"));
  return within(m.x(), s.bus.state_bound, "x0");
}

std::string check_status(const kairos::msg::Status& m, const Scenario& s, unsigned long long run_id, int f) {
  const auto n = static_cast<std::size_t>(s.n), mm = static_cast<std::size_t>(s.m);
  if (stamp_ok(m.stamp(), s, run_id) && m.follower() == f && finite_sized(m.shifted_state(), n) &&
      finite_sized(m.input_diagonal(), mm) && finite_sized(m.disturbance_diagonal(), mm) &&
      finite_sized(m.last_command(), mm) && all_within(m.shifted_state(), s.bus.state_bound) &&
      all_positive(m.input_diagonal()) && all_inside_u_bar(m.last_command(), s))
    return {};
  KAIROS_RETURN_IF_ERROR(check_stamp(m.stamp(), s, run_id));
  KAIROS_RETURN_IF_ERROR(check_source(m.follower(), f));
  KAIROS_RETURN_IF_ERROR(finite_of_size(m.shifted_state(), n, "shifted_state"));
  KAIROS_RETURN_IF_ERROR(finite_of_size(m.input_diagonal(), mm, "input_diagonal"));
  KAIROS_RETURN_IF_ERROR(finite_of_size(m.disturbance_diagonal(), mm, "disturbance_diagonal"));
  KAIROS_RETURN_IF_ERROR(finite_of_size(m.last_command(), mm, "last_command"));
  KAIROS_RETURN_IF_ERROR(within(m.shifted_state(), s.bus.state_bound, "shifted_state"));
  KAIROS_RETURN_IF_ERROR(positive_entries(m.input_diagonal(), "input_diagonal"));
  return inside_u_bar(m.last_command(), s, "last_command");
}

std::string check_command(const kairos::msg::Command& m, const Scenario& s, unsigned long long run_id, int f) {
  if (stamp_ok(m.stamp(), s, run_id) && m.follower() == f && finite_sized(m.u(), static_cast<std::size_t>(s.m)) &&
      all_inside_u_bar(m.u(), s))
    return {};
  KAIROS_RETURN_IF_ERROR(check_stamp(m.stamp(), s, run_id));
  KAIROS_RETURN_IF_ERROR(check_source(m.follower(), f));
  KAIROS_RETURN_IF_ERROR(finite_of_size(m.u(), static_cast<std::size_t>(s.m), "u"));
  return inside_u_bar(m.u(), s, "u");
}

std::string check_attack(const kairos::msg::Attack& m, const Scenario& s, unsigned long long run_id, int f) {
  if (stamp_ok(m.stamp(), s, run_id) && m.follower() == f && finite_sized(m.u(), static_cast<std::size_t>(s.m))) return {};
  KAIROS_RETURN_IF_ERROR(check_stamp(m.stamp(), s, run_id));
  KAIROS_RETURN_IF_ERROR(check_source(m.follower(), f));
  return finite_of_size(m.u(), static_cast<std::size_t>(s.m), "u_a");
}
#undef KAIROS_RETURN_IF_ERROR

void corrupt(kairos::msg::State& m, BusFault::Corruption c, const Scenario& s) {
  corrupt_vector(m.x(), c, s.bus.state_bound);
  corrupt_stamp(m.stamp(), c, s);
  if (c == BusFault::Corruption::WrongSource) m.follower(other_follower(m.follower(), s));
}
void corrupt(kairos::msg::LeaderState& m, BusFault::Corruption c, const Scenario& s) {
  corrupt_vector(m.x(), c, s.bus.state_bound);
  corrupt_stamp(m.stamp(), c, s);
}
void corrupt(kairos::msg::Status& m, BusFault::Corruption c, const Scenario& s) {
  corrupt_vector(m.shifted_state(), c, s.bus.state_bound);
  corrupt_stamp(m.stamp(), c, s);
  if (c == BusFault::Corruption::WrongSource) m.follower(other_follower(m.follower(), s));
}
void corrupt(kairos::msg::Command& m, BusFault::Corruption c, const Scenario& s) {
  corrupt_vector(m.u(), c, s.control.u_bar.maxCoeff());
  corrupt_stamp(m.stamp(), c, s);
  if (c == BusFault::Corruption::WrongSource) m.follower(other_follower(m.follower(), s));
}
void corrupt(kairos::msg::Attack& m, BusFault::Corruption c, const Scenario& s) {
  // An attack signal has no physical bound on the bus; out_of_range makes it non-finite.
  corrupt_vector(m.u(), c == BusFault::Corruption::OutOfRange ? BusFault::Corruption::PosInf : c, 0.0);
  corrupt_stamp(m.stamp(), c, s);
  if (c == BusFault::Corruption::WrongSource) m.follower(other_follower(m.follower(), s));
}

void to_message(const NeighbourStatus& st, unsigned long long run_id, long step, double t, kairos::msg::Status& m) {
  m.stamp(stamp(run_id, step, t));
  m.follower(static_cast<uint16_t>(st.id));
  assign_std(m.shifted_state(), st.shifted_state);
  assign_std(m.input_diagonal(), st.input_diagonal);
  assign_std(m.disturbance_diagonal(), st.disturbance_diagonal);
  assign_std(m.last_command(), st.last_command);
}

kairos::msg::Status to_message(const NeighbourStatus& st, unsigned long long run_id, long step, double t) {
  kairos::msg::Status m;
  to_message(st, run_id, step, t, m);
  return m;
}

NeighbourStatus from_message(const kairos::msg::Status& m) {
  return {m.follower(), to_small(m.shifted_state()), to_small(m.input_diagonal()), to_small(m.disturbance_diagonal()),
          to_small(m.last_command())};
}

void fill_from_command(FollowerRecord& f, const kairos::msg::Command* c, const SmallVec& applied, const kairos::msg::Attack* a,
                       const Scenario& s) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  // Assigned into f's vectors, which keep their storage from step to step.
  auto assign_sized = [&](Vec& out, const std::vector<double>* v, int size) {
    if (v && static_cast<int>(v->size()) == size) out = Eigen::Map<const Vec>(v->data(), size);
    else out.setConstant(size, nan);
  };
  f.command = applied;
  if (a) assign_sized(f.attack, &a->u(), static_cast<int>(a->u().size()));
  else f.attack.setZero(s.m);
  assign_sized(f.chi, c ? &c->chi() : nullptr, s.n);
  assign_sized(f.weights, c ? &c->weights() : nullptr, s.weight_columns());
  f.residual = c ? c->residual() : nan;
  f.sigma_min = c ? c->sigma_min() : nan;
  f.handovers = c ? c->handovers_accepted() : 0;
}

void command_message(const SmallVec& u, int follower, unsigned long long run_id, long step, double t,
                     kairos::msg::Command& c) {
  c.stamp(stamp(run_id, step, t));
  c.follower(static_cast<uint16_t>(follower));
  assign_std(c.u(), u);
  c.saturated(false);
  c.chi().clear();
  c.weights().clear();
  c.residual(std::numeric_limits<double>::quiet_NaN());
  c.sigma_min(0.0);
  c.handovers_accepted(0);
  c.handovers_rejected(0);
}

kairos::msg::Command command_message(const Vec& u, int follower, unsigned long long run_id, long step, double t) {
  kairos::msg::Command c;
  command_message(SmallVec(u), follower, run_id, step, t, c);
  return c;
}

}  // namespace kairos::dds
