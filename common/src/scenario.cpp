#include "kairos/scenario.hpp"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <set>
#include <sstream>

namespace kairos {
namespace {

constexpr int kMaxFollowers = 64;
constexpr int kMaxInputDim = kMaxStateDim / 2;  // n = 2m <= kMaxStateDim (linalg.hpp)
constexpr int kMaxBasis = 512;
const std::vector<std::pair<std::string, CriticSpec::Basis>> kBasisNames{
    {"gaussian", CriticSpec::Basis::Gaussian},
    {"gaussian_bowl", CriticSpec::Basis::GaussianBowl},
    {"quadratic", CriticSpec::Basis::Quadratic},
    {"quadratic_bowl", CriticSpec::Basis::QuadraticBowl}};
constexpr long kMaxSteps = 100'000'000;

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsScalar()) return "'" + node.Scalar() + "'";
  if (node.IsSequence()) return "a list of " + std::to_string(node.size());
  if (node.IsMap()) return "a mapping";
  return "an unknown node";
}

// Reads one YAML mapping, remembering which keys were used, so that unknown
// keys are reported when the mapping is done.
class MapReader {
 public:
  MapReader(const YAML::Node& node, std::string path, const std::string& file)
      : node_(node), path_(std::move(path)), file_(file) {
    if (node_.IsDefined() && !node_.IsNull() && !node_.IsMap())
      fail("", "expected a mapping, got " + describe(node_));
  }

  [[noreturn]] void fail(const std::string& key, const std::string& message) const {
    throw ScenarioError(file_, join(key), message);
  }
  std::string join(const std::string& key) const {
    if (key.empty()) return path_;
    return path_.empty() ? key : path_ + "." + key;
  }
  const std::string& file() const { return file_; }

  bool has(const std::string& key) const {
    return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
  }
  YAML::Node raw(const std::string& key) {
    seen_.insert(key);
    return node_.IsMap() ? node_[key] : YAML::Node();
  }
  YAML::Node required(const std::string& key) {
    if (!has(key)) fail(key, "is required but missing");
    return raw(key);
  }
  MapReader map(const std::string& key) { return MapReader(raw(key), join(key), file_); }

  double number(const std::string& key, std::optional<double> def = std::nullopt) {
    if (!has(key)) {
      raw(key);
      if (!def) fail(key, "is required but missing (expected a number)");
      return *def;
    }
    return scalar_number(raw(key), join(key));
  }
  std::optional<double> number_or_auto(const std::string& key, std::optional<double> def = std::nullopt) {
    if (!has(key)) return raw(key), def;
    const auto n = raw(key);
    if (n.IsScalar() && n.Scalar() == "auto") return std::nullopt;
    return scalar_number(n, join(key));
  }
  long integer(const std::string& key, std::optional<long> def = std::nullopt) {
    if (!has(key)) {
      raw(key);
      if (!def) fail(key, "is required but missing (expected an integer)");
      return *def;
    }
    const auto n = raw(key);
    const double v = scalar_number(n, join(key));
    if (v != std::floor(v) || std::abs(v) > 1e15)
      throw ScenarioError(file_, join(key), "expected an integer, got " + describe(n));
    return static_cast<long>(v);
  }
  bool boolean(const std::string& key, bool def) {
    if (!has(key)) return raw(key), def;
    const auto n = raw(key);
    bool b = false;
    if (!n.IsScalar() || !YAML::convert<bool>::decode(n, b))
      throw ScenarioError(file_, join(key), "expected true or false, got " + describe(n));
    return b;
  }
  std::string text(const std::string& key, std::optional<std::string> def = std::nullopt) {
    if (!has(key)) {
      raw(key);
      if (!def) fail(key, "is required but missing (expected a string)");
      return *def;
    }
    const auto n = raw(key);
    if (!n.IsScalar()) throw ScenarioError(file_, join(key), "expected a string, got " + describe(n));
    return n.Scalar();
  }
  template <class E>
  E choice(const std::string& key, const std::vector<std::pair<std::string, E>>& options, std::optional<E> def) {
    if (!has(key) && def) return raw(key), *def;
    const std::string v = text(key);
    for (const auto& [name, value] : options)
      if (name == v) return value;
    std::string list;
    for (const auto& o : options) list += (list.empty() ? "" : ", ") + o.first;
    fail(key, "expected one of " + list + ", got '" + v + "'");
  }
  Vec vector(const std::string& key, int size, std::optional<Vec> def = std::nullopt) {
    if (!has(key)) {
      raw(key);
      if (!def) fail(key, "is required but missing (expected a list of " + std::to_string(size) + " numbers)");
      return *def;
    }
    return read_vector(raw(key), join(key), size);
  }

  // Every key of the mapping must have been read.
  void done() const {
    if (!node_.IsMap()) return;
    for (const auto& kv : node_) {
      const auto key = kv.first.as<std::string>();
      if (!seen_.count(key)) {
        std::string known;
        for (const auto& s : seen_) known += (known.empty() ? "" : ", ") + s;
        fail(key, "unknown field (known here: " + known + ")");
      }
    }
  }

  double scalar_number(const YAML::Node& n, const std::string& path) const {
    double v = 0.0;
    if (!n.IsScalar() || !YAML::convert<double>::decode(n, v))
      throw ScenarioError(file_, path, "expected a number, got " + describe(n));
    if (!std::isfinite(v)) throw ScenarioError(file_, path, "expected a finite number, got " + describe(n));
    return v;
  }
  Vec read_vector(const YAML::Node& n, const std::string& path, int size) const {
    if (!n.IsSequence())
      throw ScenarioError(file_, path, "expected a list of " + (size >= 0 ? std::to_string(size) + " " : "") +
                                           "numbers, got " + describe(n));
    if (size >= 0 && static_cast<int>(n.size()) != size)
      throw ScenarioError(file_, path,
                          "expected " + std::to_string(size) + " numbers, got " + std::to_string(n.size()));
    Vec v(static_cast<Eigen::Index>(n.size()));
    for (std::size_t k = 0; k < n.size(); ++k)
      v(static_cast<Eigen::Index>(k)) = scalar_number(n[k], path + "[" + std::to_string(k) + "]");
    return v;
  }
  Mat read_matrix(const YAML::Node& n, const std::string& path, int rows, int cols) const {
    if (!n.IsSequence()) throw ScenarioError(file_, path, "expected a list of rows, got " + describe(n));
    if (rows >= 0 && static_cast<int>(n.size()) != rows)
      throw ScenarioError(file_, path, "expected " + std::to_string(rows) + " rows, got " + std::to_string(n.size()));
    const int r = static_cast<int>(n.size());
    Mat m(r, std::max(cols, 0));
    for (int i = 0; i < r; ++i) {
      const auto row = read_vector(n[static_cast<std::size_t>(i)], path + "[" + std::to_string(i) + "]", cols);
      if (i == 0 && cols < 0) m.resize(r, row.size());
      if (row.size() != m.cols())
        throw ScenarioError(file_, path + "[" + std::to_string(i) + "]",
                            "expected " + std::to_string(m.cols()) + " numbers like row 0, got " +
                                std::to_string(row.size()));
      m.row(i) = row.transpose();
    }
    return m;
  }

 private:
  YAML::Node node_;
  std::string path_;
  const std::string& file_;
  std::set<std::string> seen_;
};

// --- value checks ----------------------------------------------------------

void require(MapReader& r, const std::string& key, bool ok, const std::string& what, double got) {
  if (!ok) {
    std::ostringstream s;
    s << "expected " << what << ", got " << got;
    r.fail(key, s.str());
  }
}
double positive(MapReader& r, const std::string& key, std::optional<double> def = std::nullopt) {
  const double v = r.number(key, def);
  require(r, key, v > 0, "a number > 0", v);
  return v;
}
double nonnegative(MapReader& r, const std::string& key, std::optional<double> def = std::nullopt) {
  const double v = r.number(key, def);
  require(r, key, v >= 0, "a number >= 0", v);
  return v;
}
double open_unit(MapReader& r, const std::string& key, double def) {
  const double v = r.number(key, def);
  require(r, key, v > 0 && v < 1, "a number in (0, 1)", v);
  return v;
}
Vec positive_vector(MapReader& r, const std::string& key, int size, std::optional<Vec> def = std::nullopt) {
  Vec v = r.vector(key, size, std::move(def));
  for (Eigen::Index k = 0; k < v.size(); ++k)
    if (!(v(k) > 0))
      r.fail(key + "[" + std::to_string(k) + "]", "expected a number > 0, got " + std::to_string(v(k)));
  return v;
}
long steps_of(MapReader& r, const std::string& key, double value, double dt) {
  const double ratio = value / dt;
  const double rounded = std::round(ratio);
  if (std::abs(ratio - rounded) > 1e-6 * std::max(1.0, ratio) || rounded < 1)
    r.fail(key, "expected a positive multiple of time.dt = " + std::to_string(dt) + ", got " + std::to_string(value));
  return static_cast<long>(rounded);
}

// --- sections --------------------------------------------------------------

SinusoidTerm read_term(const YAML::Node& n, const std::string& path, const std::string& file) {
  MapReader r(n, path, file);
  if (!n.IsMap()) r.fail("", "expected a term {kind, amplitude, frequency, phase}, got " + describe(n));
  SinusoidTerm t;
  t.kind = r.choice<SinusoidTerm::Kind>("kind", {{"sin", SinusoidTerm::Kind::Sin}, {"cos", SinusoidTerm::Kind::Cos}},
                                        std::nullopt);
  t.amplitude = r.number("amplitude");
  t.frequency = r.number("frequency");
  t.phase = r.number("phase", 0.0);
  r.done();
  return t;
}

DecayingSinusoids read_signal(MapReader r, int channels) {
  DecayingSinusoids s;
  const auto shape = r.text("shape", std::string("decaying_sinusoids"));
  if (shape != "decaying_sinusoids") r.fail("shape", "expected decaying_sinusoids, got '" + shape + "'");
  s.start = nonnegative(r, "start", 0.0);
  if (r.has("stop")) {
    s.stop = r.number("stop");
    require(r, "stop", s.stop > s.start, "a time after start", s.stop);
  } else {
    r.raw("stop");
  }
  s.decay = nonnegative(r, "decay", 0.0);
  const auto ch = r.required("channels");
  if (!ch.IsSequence() || static_cast<int>(ch.size()) != channels)
    r.fail("channels", "expected " + std::to_string(channels) + " channels (one list of terms per input), got " +
                           describe(ch));
  for (std::size_t c = 0; c < ch.size(); ++c) {
    const std::string path = r.join("channels") + "[" + std::to_string(c) + "]";
    if (!ch[c].IsSequence()) throw ScenarioError(r.file(), path, "expected a list of terms, got " + describe(ch[c]));
    std::vector<SinusoidTerm> terms;
    for (std::size_t k = 0; k < ch[c].size(); ++k)
      terms.push_back(read_term(ch[c][k], path + "[" + std::to_string(k) + "]", r.file()));
    s.channels.push_back(std::move(terms));
  }
  r.done();
  return s;
}

InputModelSpec read_input_model(MapReader r, int m, bool paper_defaults) {
  InputModelSpec s;
  using M = InputModelSpec::Model;
  s.model = r.choice<M>("model", {{"constant", M::Constant}, {"paper_planar", M::PaperPlanar}},
                        paper_defaults ? M::PaperPlanar : M::Constant);
  if (s.model == M::PaperPlanar) {
    if (m != 2) r.fail("model", "paper_planar needs a planar follower (m = 2), got m = " + std::to_string(m));
    s.base = r.vector("base", m, Vec{{1.0, 0.95}});
    s.amplitude = r.vector("amplitude", m, Vec{{0.08, 0.08}});
    s.frequency = r.vector("frequency", m, Vec{{0.30, 0.25}});
    s.phase_step = r.vector("phase_step", m, Vec{{0.20, -0.20}});
    s.trig = {SinusoidTerm::Kind::Cos, SinusoidTerm::Kind::Sin};
    if (r.has("trig")) {
      const auto n = r.raw("trig");
      if (!n.IsSequence() || static_cast<int>(n.size()) != m) r.fail("trig", "expected a list of " + std::to_string(m) + " of sin|cos");
      for (int l = 0; l < m; ++l) {
        const auto v = n[static_cast<std::size_t>(l)].Scalar();
        if (v != "sin" && v != "cos") r.fail("trig[" + std::to_string(l) + "]", "expected sin or cos, got '" + v + "'");
        s.trig[static_cast<std::size_t>(l)] = v == "sin" ? SinusoidTerm::Kind::Sin : SinusoidTerm::Kind::Cos;
      }
    } else {
      r.raw("trig");
    }
    const Vec floor = s.base.cwiseAbs() - s.amplitude.cwiseAbs();
    for (int l = 0; l < m; ++l)
      if (!(s.base(l) > std::abs(s.amplitude(l))))
        r.fail("base[" + std::to_string(l) + "]", "must exceed |amplitude| so that the input gain stays positive, got " +
                                                      std::to_string(s.base(l)));
  } else {
    s.base = positive_vector(r, "base", m, Vec::Ones(m));
  }
  r.done();
  return s;
}

DriftSpec read_drift(MapReader r, int m) {
  DriftSpec d;
  using M = DriftSpec::Model;
  d.model = r.choice<M>("model", {{"paper_planar", M::PaperPlanar}, {"damped_double_integrator", M::DampedDoubleIntegrator}},
                        M::PaperPlanar);
  if (d.model == M::PaperPlanar) {
    if (m != 2) r.fail("model", "paper_planar needs a planar follower (m = 2), got m = " + std::to_string(m));
    d.damping = r.vector("damping", 2, Vec{{0.30, 0.28}});
    d.sin_gain = r.vector("sin_gain", 2, Vec{{0.16, 0.15}});
    d.sin_freq = r.vector("sin_freq", 2, Vec{{0.45, 0.42}});
    d.cross_gain = r.number("cross_gain", 0.05);
    d.cross_scale = positive(r, "cross_scale", 8.0);
    d.forcing_amplitude = r.number("forcing_amplitude", 0.035);
    d.forcing_frequency = r.vector("forcing_frequency", 2, Vec{{0.80, 0.70}});
    d.phase_step = r.number("phase_step", 0.7);
    d.coupling_gain = r.number("coupling_gain", 0.02);
    d.coupling_softening = nonnegative(r, "coupling_softening", 0.20);
  } else {
    d.damping = r.vector("damping", m, Vec::Zero(m));
  }
  r.done();
  return d;
}

LeaderSpec read_leader(MapReader r, int n, int m) {
  LeaderSpec l;
  const auto model = r.text("model", std::string("forced_oscillator"));
  if (model != "forced_oscillator") r.fail("model", "expected forced_oscillator, got '" + model + "'");
  l.x0 = r.vector("x0", n);
  l.stiffness = r.vector("stiffness", m, Vec::Zero(m));
  l.damping = r.vector("damping", m, Vec::Zero(m));
  l.amplitude = r.vector("amplitude", m, Vec::Zero(m));
  l.frequency = r.vector("frequency", m, Vec::Zero(m));
  l.phase = r.vector("phase", m, Vec::Zero(m));
  r.done();
  return l;
}


// --- attacks ---------------------------------------------------------------

// The u_c columns of follower `follower` in a telemetry.csv (one row a step).
void load_recording(AttackSpec& a, MapReader& r, int m) {
  std::ifstream in(a.file);
  if (!in) r.fail("file", "cannot open the recorded run '" + a.file + "'");
  std::string line;
  if (!std::getline(in, line)) r.fail("file", "'" + a.file + "' is empty (expected a telemetry.csv)");
  std::vector<std::string> header;
  {
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) header.push_back(c);
  }
  std::vector<std::size_t> cols;
  for (int c = 0; c < m; ++c) {
    const std::string name = "uc" + std::to_string(a.follower) + "_" + std::to_string(c);
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) r.fail("follower", "'" + a.file + "' has no column " + name + " (is it a telemetry.csv of a run with that follower?)");
    cols.push_back(static_cast<std::size_t>(it - header.begin()));
  }
  std::vector<double> times;
  for (long row = 2; std::getline(in, line); ++row) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (cells.size() != header.size())
      r.fail("file", "'" + a.file + "' line " + std::to_string(row) + " has " + std::to_string(cells.size()) + " cells, the header " + std::to_string(header.size()));
    Vec u(m);
    for (int c = 0; c < m; ++c) {
      char* end = nullptr;
      u(c) = std::strtod(cells[cols[static_cast<std::size_t>(c)]].c_str(), &end);
      if (!std::isfinite(u(c))) r.fail("file", "'" + a.file + "' line " + std::to_string(row) + ": a recorded command is not a finite number");
    }
    times.push_back(std::strtod(cells[0].c_str(), nullptr));
    a.recording.push_back(std::move(u));
  }
  if (a.recording.size() < 2) r.fail("file", "'" + a.file + "' holds fewer than two steps");
  a.recording_dt = times[1] - times[0];
  if (!(a.recording_dt > 0)) r.fail("file", "'" + a.file + "': the time column does not increase");
}

// critic.initial_from: the critic in charge of every agent at the end of an earlier run.
void load_initial_critics(Scenario& s, const std::string& file) {
  namespace fs = std::filesystem;
  const std::string field = "critic.initial_from";
  fs::path p = s.critic.initial_from;
  if (fs::is_directory(p)) p /= "summary.json";
  const std::string where = fs::absolute(p).string();
  std::ifstream in(p);
  if (!in) throw ScenarioError(file, field, "cannot open '" + where + "' (a run directory or its summary.json)");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(in);
  } catch (const std::exception& e) {
    throw ScenarioError(file, field, "'" + where + "' is not JSON: " + e.what());
  }
  if (!j.contains("agents") || !j["agents"].is_array())
    throw ScenarioError(file, field, "'" + where + "' has no agents[] (is it a summary.json?)");
  const int N = s.followers_count();
  s.critic.initial_critics.assign(static_cast<std::size_t>(N), InitialCritic{});
  std::vector<bool> seen(static_cast<std::size_t>(N), false);
  const int kl = s.learning.learner.basis ? 3 : s.critic.size();
  for (const auto& a : j["agents"]) {
    const int id = a.value("id", 0);
    if (id < 1 || id > N) throw ScenarioError(file, field, "'" + where + "': agent id " + std::to_string(id) + " is not a follower of this scenario");
    auto& ic = s.critic.initial_critics[static_cast<std::size_t>(id - 1)];
    if (seen[static_cast<std::size_t>(id - 1)])
      throw ScenarioError(file, field, "'" + where + "': agent " + std::to_string(id) + " appears twice");
    if (a.contains("transient_plan")) {
      if (!a["transient_plan"].is_boolean())
        throw ScenarioError(file, field, "'" + where + "': agent " + std::to_string(id) + ": transient_plan must be true or false");
      ic.planned_transient = a["transient_plan"].get<bool>();
    }
    if (ic.planned_transient) {
      if (!s.learning.learner.basis || *s.learning.learner.basis != CriticSpec::Basis::QuadraticBowl)
        throw ScenarioError(file, field, "'" + where + "': agent " + std::to_string(id) +
                                             ": a planned transient needs learning.learner.basis: quadratic_bowl (its critic is one)");
      seen[static_cast<std::size_t>(id - 1)] = true;
      continue;
    }
    ic.learned = a.value("learned_in_charge", false);
    const char* key = ic.learned ? "weights_in_charge" : "weights_final";
    if (!a.contains(key) || !a[key].is_array())
      throw ScenarioError(file, field, "'" + where + "': agent " + std::to_string(id) + " has no " + key);
    std::vector<double> w;
    for (const auto& x : a[key]) {
      if (!x.is_number()) throw ScenarioError(file, field, "'" + where + "': agent " + std::to_string(id) + ": " + key + " holds a non-number");
      w.push_back(x.get<double>());
    }
    ic.weights = Eigen::Map<const Vec>(w.data(), static_cast<Eigen::Index>(w.size()));
    const int expect = ic.learned ? kl : s.critic.size();
    if (ic.learned && !s.learning.learner.basis)
      throw ScenarioError(file, field, "'" + where + "': agent " + std::to_string(id) +
                                           " ended with a learned critic of its own basis; this scenario has no learning.learner.basis");
    if (ic.weights.size() != expect || !ic.weights.allFinite())
      throw ScenarioError(file, field, "'" + where + "': agent " + std::to_string(id) + ": " + key + " has " +
                                           std::to_string(ic.weights.size()) + " finite numbers, this scenario's critic needs " +
                                           std::to_string(expect));
    if (ic.learned) {
      const auto& v = ic.weights;
      if (!(v(0) > 0 && v(2) > 0 && std::abs(v(1)) < 2.0 * std::sqrt(v(0) * v(2))))
        throw ScenarioError(file, field, "'" + where + "': agent " + std::to_string(id) + "'s learned critic is not a bowl");
    }
    seen[static_cast<std::size_t>(id - 1)] = true;
  }
  for (int i = 0; i < N; ++i)
    if (!seen[static_cast<std::size_t>(i)])
      throw ScenarioError(file, field, "'" + where + "' has no critic for agent " + std::to_string(i + 1));
}

AttackSpec read_attack(const YAML::Node& node, const std::string& path, const std::string& file, int N, int m, double dt) {
  YAML::Node copy = YAML::Clone(node);
  MapReader a(copy, path, file);
  AttackSpec as;
  as.target = static_cast<int>(a.integer("target"));
  if (as.target < 1 || as.target > N)
    a.fail("target", "expected a follower id in 1.." + std::to_string(N) + ", got " + std::to_string(as.target));
  using S = AttackSpec::Shape;
  as.shape = a.choice<S>("shape", {{"decaying_sinusoids", S::DecayingSinusoids}, {"constant", S::Constant},
                                    {"ramp", S::Ramp}, {"random", S::Random}, {"replay", S::Replay}},
                         S::DecayingSinusoids);
  if (as.shape == S::DecayingSinusoids) {
    copy.remove("target");
    as.signal = read_signal(MapReader(copy, path, file), m);
    as.start = as.signal.start;
    as.stop = as.signal.stop;
    return as;
  }
  as.start = nonnegative(a, "start", 0.0);
  if (a.has("stop")) {
    as.stop = a.number("stop");
    require(a, "stop", as.stop > as.start, "a time after start", as.stop);
  } else {
    a.raw("stop");
  }
  switch (as.shape) {
    case S::Constant: as.value = a.vector("value", m); break;
    case S::Ramp:
      as.value = a.vector("value", m, Vec::Zero(m));
      as.slope = a.vector("slope", m);
      break;
    case S::Random: {
      as.amplitude = a.vector("amplitude", m);
      for (Eigen::Index c = 0; c < m; ++c)
        if (as.amplitude(c) < 0) a.fail("amplitude[" + std::to_string(c) + "]", "expected a number >= 0, got " + std::to_string(as.amplitude(c)));
      const long seed = a.integer("seed", 1);
      require(a, "seed", seed >= 0, "an integer >= 0", static_cast<double>(seed));
      as.seed = static_cast<std::uint64_t>(seed);
      break;
    }
    case S::Replay: {
      as.file = a.text("file");
      if (!as.file.empty() && as.file[0] != '/') {
        const auto slash = file.find_last_of('/');
        if (slash != std::string::npos) as.file = file.substr(0, slash + 1) + as.file;
      }
      as.follower = static_cast<int>(a.integer("follower", as.target));
      require(a, "follower", as.follower >= 1, "a follower id >= 1", as.follower);
      as.delay = nonnegative(a, "delay", 0.0);
      as.gain = a.number("gain", 1.0);
      load_recording(as, a, m);
      if (std::abs(as.recording_dt - dt) > 1e-9)
        a.fail("file", "the recorded run has a step of " + std::to_string(as.recording_dt) + " s, this scenario " + std::to_string(dt) + " s");
      break;
    }
    default: break;
  }
  a.done();
  return as;
}

// --- bus and faults --------------------------------------------------------

BusTopic read_topic(MapReader& r, const std::string& key, const std::vector<BusTopic>& allowed) {
  std::vector<std::pair<std::string, BusTopic>> options;
  for (BusTopic t : allowed) options.push_back({topic_name(t), t});
  return r.choice<BusTopic>(key, options, std::nullopt);
}

int follower_id(MapReader& r, const std::string& key, int N, std::optional<long> def) {
  const long id = r.integer(key, def);
  if (def && id == *def) return static_cast<int>(id);
  if (id < 1 || id > N) r.fail(key, "expected a follower id in 1.." + std::to_string(N) + ", got " + std::to_string(id));
  return static_cast<int>(id);
}

void read_fault_event(const YAML::Node& node, const std::string& path, const std::string& file, Scenario& s) {
  MapReader e(node, path, file);
  if (!node.IsMap()) e.fail("", "expected a fault mapping {kind, ...}, got " + describe(node));
  const int N = s.followers_count();
  const std::string kind = e.text("kind");
  auto window = [&](double& start, double& duration) {
    start = e.number("start");
    require(e, "start", start >= s.time.dt - 1e-12, "a time >= time.dt (step 0 is always fault-free, so every reader has a value to hold)", start);
    duration = positive(e, "duration");
    if (start >= s.time.horizon) e.fail("start", "the fault starts at or after the horizon (" + std::to_string(s.time.horizon) + " s)");
  };
  if (kind == "kill") {
    ProcessFault p;
    using P = ProcessFault::Process;
    p.process = e.choice<P>("process", {{"agent", P::Agent}, {"leader", P::Leader}, {"attacker", P::Attacker}}, std::nullopt);
    if (p.process == P::Agent) p.agent = follower_id(e, "agent", N, std::nullopt);
    else if (e.has("agent")) e.fail("agent", "only meaningful with process: agent");
    else e.raw("agent");
    p.at = positive(e, "at");
    if (p.at >= s.time.horizon) e.fail("at", "the kill is at or after the horizon (" + std::to_string(s.time.horizon) + " s)");
    if (e.has("restart_after")) p.restart_after = positive(e, "restart_after");
    else e.raw("restart_after");
    for (const auto& q : s.faults.process)
      if (q.name() == p.name()) e.fail("process", p.name() + " already has a kill event; one per process");
    s.faults.process.push_back(p);
  } else if (kind == "spoof") {
    SpoofSpec sp;
    sp.topic = read_topic(e, "topic", {BusTopic::Status, BusTopic::Command});
    sp.victim = follower_id(e, "victim", N, std::nullopt);
    window(sp.start, sp.duration);
    sp.bias = e.vector("bias", sp.topic == BusTopic::Status ? s.n : s.m);
    if (sp.topic == BusTopic::Command)
      for (Eigen::Index c = 0; c < s.m; ++c)
        if (!(std::abs(sp.bias(c)) < s.control.u_bar(c)))
          e.fail("bias[" + std::to_string(c) + "]", "a forged command must lie inside (-u_bar, u_bar) to pass validation, got " + std::to_string(sp.bias(c)));
    s.faults.spoof.push_back(sp);
  } else {
    BusFault f;
    using K = BusFault::Kind;
    const std::vector<std::pair<std::string, K>> kinds{{"drop", K::Drop}, {"delay", K::Delay}, {"duplicate", K::Duplicate},
                                                       {"reorder", K::Reorder}, {"freeze", K::Freeze}, {"corrupt", K::Corrupt}};
    bool found = false;
    for (const auto& [name, k] : kinds)
      if (name == kind) f.kind = k, found = true;
    if (!found)
      e.fail("kind", "expected one of drop, delay, duplicate, reorder, freeze, corrupt, kill, spoof, got '" + kind + "'");
    f.topic = read_topic(e, "topic", {BusTopic::State, BusTopic::Leader, BusTopic::Status, BusTopic::Command, BusTopic::Attack});
    if (f.topic == BusTopic::Attack && s.attacks.empty()) e.fail("topic", "the scenario has no attacks, so no attack topic");
    if (f.topic == BusTopic::Leader) {
      if (e.has("source")) e.fail("source", "the leader topic has no source follower");
      e.raw("source");
    } else {
      f.source = follower_id(e, "source", N, 0L);
    }
    if (f.topic == BusTopic::Status || f.topic == BusTopic::Leader) {
      f.reader = follower_id(e, "reader", N, 0L);
      if (f.reader != 0 && f.topic == BusTopic::Status && f.source != 0 && !(s.graph.a(f.reader - 1, f.source - 1) > 0))
        e.fail("reader", "follower " + std::to_string(f.reader) + " does not read the status of follower " + std::to_string(f.source) + " (a_ij = 0)");
      if (f.reader != 0 && f.topic == BusTopic::Leader && !(s.graph.b(f.reader - 1) > 0))
        e.fail("reader", "follower " + std::to_string(f.reader) + " is not pinned, so it does not read the leader");
    } else if (e.has("reader")) {
      e.fail("reader", std::string("only status and leader links have a choice of reader (") + topic_name(f.topic) +
                           (f.topic == BusTopic::State ? " is read by its own agent)" : " is read by the plant)"));
    } else {
      e.raw("reader");
    }
    window(f.start, f.duration);
    const bool probabilistic = f.kind == K::Drop || f.kind == K::Duplicate || f.kind == K::Corrupt;
    if (probabilistic) {
      f.probability = e.number("probability", 1.0);
      require(e, "probability", f.probability >= 0 && f.probability <= 1, "a probability in [0, 1]", f.probability);
    } else if (e.has("probability")) {
      e.fail("probability", std::string("only meaningful for drop, duplicate and corrupt, not ") + kind);
    } else {
      e.raw("probability");
    }
    if (f.kind == K::Delay) {
      f.delay_steps = static_cast<int>(e.integer("steps"));
      require(e, "steps", f.delay_steps >= 1 && f.delay_steps <= 1000, "an integer in 1..1000", f.delay_steps);
    } else if (e.has("steps")) {
      e.fail("steps", "only meaningful for delay");
    } else {
      e.raw("steps");
    }
    if (f.kind == K::Corrupt) {
      using C = BusFault::Corruption;
      f.corruption = e.choice<C>("value", {{"nan", C::NaN}, {"inf", C::PosInf}, {"-inf", C::NegInf}, {"out_of_range", C::OutOfRange},
                                           {"wrong_step", C::WrongStep}, {"wrong_source", C::WrongSource}, {"wrong_run", C::WrongRun}},
                                 C::NaN);
    } else if (e.has("value")) {
      e.fail("value", "only meaningful for corrupt");
    } else {
      e.raw("value");
    }
    s.faults.bus.push_back(f);
  }
  e.done();
}

Scenario parse(const YAML::Node& root, const std::string& file) {
  if (!root.IsMap()) throw ScenarioError(file, "", "expected a YAML mapping at the top, got " + describe(root));
  MapReader top(root, "", file);
  Scenario s;
  s.source = file;
  const long version = top.integer("kairos", 1);
  if (version != 1) top.fail("kairos", "schema version 1 is the only one this build reads, got " + std::to_string(version));
  s.name = top.text("name", std::string("unnamed"));

  {
    auto t = top.map("time");
    s.time.dt = positive(t, "dt", 0.01);
    s.time.horizon = positive(t, "horizon", 60.0);
    const auto integrator = t.text("integrator", std::string("rk4"));
    if (integrator != "rk4") t.fail("integrator", "expected rk4, got '" + integrator + "'");
    const double steps = s.time.horizon / s.time.dt;
    if (steps > static_cast<double>(kMaxSteps))
      t.fail("horizon", "horizon / dt = " + std::to_string(steps) + " steps is more than the limit of " +
                            std::to_string(kMaxSteps));
    steps_of(t, "horizon", s.time.horizon, s.time.dt);
    t.done();
  }

  // Dimensions follow from the leader's state: n = 2m.
  {
    auto l = top.map("leader");
    const auto x0 = l.required("x0");
    if (!x0.IsSequence() || x0.size() == 0 || x0.size() % 2 != 0 || static_cast<int>(x0.size()) > 2 * kMaxInputDim)
      l.fail("x0", "expected an even-length list col(p0, v0) of at most " + std::to_string(2 * kMaxInputDim) +
                       " numbers, got " + describe(x0));
    s.n = static_cast<int>(x0.size());
    s.m = s.n / 2;
    s.leader = read_leader(std::move(l), s.n, s.m);
  }
  const int n = s.n, m = s.m;

  // Followers before the graph, so that the graph can be checked against them.
  {
    const auto list = top.required("followers");
    if (!list.IsSequence() || list.size() == 0)
      top.fail("followers", "expected a non-empty list of followers, got " + describe(list));
    if (static_cast<int>(list.size()) > kMaxFollowers)
      top.fail("followers", std::to_string(list.size()) + " followers is more than the limit of " +
                                std::to_string(kMaxFollowers));
    std::map<int, std::size_t> where;
    for (std::size_t k = 0; k < list.size(); ++k) {
      MapReader f(list[k], "followers[" + std::to_string(k) + "]", file);
      if (!list[k].IsMap()) f.fail("", "expected a follower mapping {id, offset, x0}, got " + describe(list[k]));
      FollowerSpec fs;
      fs.id = static_cast<int>(f.integer("id"));
      if (fs.id < 1 || fs.id > static_cast<int>(list.size()))
        f.fail("id", "expected an id in 1.." + std::to_string(list.size()) + " (ids number the followers 1..N), got " +
                         std::to_string(fs.id));
      if (where.count(fs.id))
        f.fail("id", "duplicate follower id " + std::to_string(fs.id) + " (also followers[" +
                         std::to_string(where[fs.id]) + "])");
      where[fs.id] = k;
      fs.offset = f.vector("offset", n);
      fs.x0 = f.vector("x0", n);
      if (f.has("disturbance")) fs.disturbance = read_signal(f.map("disturbance"), m);
      else f.raw("disturbance");
      f.done();
      s.followers.push_back(std::move(fs));
    }
    std::sort(s.followers.begin(), s.followers.end(), [](const auto& a, const auto& b) { return a.id < b.id; });
  }
  const int N = s.followers_count();

  {
    auto g = top.map("graph");
    const Mat a = g.read_matrix(g.required("adjacency"), g.join("adjacency"), N, N);
    const Vec b = g.read_vector(g.required("pinning"), g.join("pinning"), N);
    for (int i = 0; i < N; ++i) {
      if (a(i, i) != 0.0)
        g.fail("adjacency[" + std::to_string(i) + "][" + std::to_string(i) + "]",
               "follower " + std::to_string(i + 1) + " has a self-loop; the diagonal must be 0");
      if (b(i) < 0) g.fail("pinning[" + std::to_string(i) + "]", "expected a gain >= 0, got " + std::to_string(b(i)));
      for (int j = 0; j < N; ++j)
        if (a(i, j) < 0)
          g.fail("adjacency[" + std::to_string(i) + "][" + std::to_string(j) + "]",
                 "expected a weight >= 0, got " + std::to_string(a(i, j)));
    }
    s.graph = Graph(a, b);
    const auto unreachable = s.graph.unreachable_from_leader();
    if (!unreachable.empty() || !s.graph.leader_globally_reachable()) {
      std::string who;
      for (int i : unreachable) who += (who.empty() ? "" : ", ") + std::to_string(i + 1);
      g.fail("", "the leader is not globally reachable (H = L + B0 is singular)" +
                     (who.empty() ? std::string() : ": no directed path from the leader to follower(s) " + who));
    }
    g.done();
  }

  {
    auto p = top.map("plant");
    s.drift = read_drift(p.map("drift"), m);
    s.input_matrix = read_input_model(p.map("input_matrix"), m, /*paper_defaults=*/m == 2);
    s.disturbance_matrix = read_input_model(p.map("disturbance_matrix"), m, /*paper_defaults=*/false);
    p.done();
  }

  {
    const auto list = top.raw("attacks");
    if (list.IsDefined() && !list.IsNull()) {
      if (!list.IsSequence()) top.fail("attacks", "expected a list of attacks, got " + describe(list));
      for (std::size_t k = 0; k < list.size(); ++k) {
        const std::string path = "attacks[" + std::to_string(k) + "]";
        if (!list[k].IsMap()) throw ScenarioError(file, path, "expected an attack mapping, got " + describe(list[k]));
        s.attacks.push_back(read_attack(list[k], path, file, N, m, s.time.dt));
      }
    }
  }

  {
    auto c = top.map("control");
    s.control.u_bar = positive_vector(c, "u_bar", m);
    s.control.r = positive_vector(c, "r", m);
    s.control.r_neighbour = positive_vector(c, "r_neighbour", m, s.control.r);
    c.done();
  }

  {
    auto c = top.map("critic");
    using B = CriticSpec::Basis;
    s.critic.basis = c.choice<B>(
        "basis", kBasisNames, B::Gaussian);
    s.critic.normalisation = positive_vector(c, "normalisation", n, Vec::Ones(n));
    int k = 0;
    if (s.critic.basis == B::Quadratic || s.critic.basis == B::QuadraticBowl) {
      const std::string which = s.critic.basis == B::Quadratic ? "quadratic" : "quadratic_bowl";
      if (c.has("centres")) c.fail("centres", "the " + which + " basis has no centres");
      if (c.has("widths")) c.fail("widths", "the " + which + " basis has no widths");
      c.raw("centres");
      c.raw("widths");
      k = s.critic.basis == B::Quadratic ? n * (n + 1) / 2 : 3;
    } else {
      s.critic.centres = c.read_matrix(c.required("centres"), c.join("centres"), -1, n);
      k = static_cast<int>(s.critic.centres.rows());
      if (k < 1 || k > kMaxBasis)
        c.fail("centres", "expected between 1 and " + std::to_string(kMaxBasis) + " centres, got " + std::to_string(k));
      const auto w = c.required("widths");
      if (w.IsScalar()) s.critic.widths = Vec::Constant(k, c.scalar_number(w, c.join("widths")));
      else s.critic.widths = c.read_vector(w, c.join("widths"), k);
      for (int j = 0; j < k; ++j)
        if (!(s.critic.widths(j) > 0))
          c.fail("widths[" + std::to_string(j) + "]", "expected a width > 0, got " + std::to_string(s.critic.widths(j)));
    }
    const auto w0 = c.required("initial_weights");
    if (w0.IsScalar()) s.critic.initial_weights = Vec::Constant(k, c.scalar_number(w0, c.join("initial_weights")));
    else s.critic.initial_weights = c.read_vector(w0, c.join("initial_weights"), k);
    s.critic.initial_from = c.text("initial_from", std::string());
    if (s.critic.basis == B::QuadraticBowl) {
      const auto& w = s.critic.initial_weights;
      if (!(w(0) > 0 && w(2) > 0 && std::abs(w(1)) < 2.0 * std::sqrt(w(0) * w(2))))
        c.fail("initial_weights", "a quadratic_bowl critic [a, b, c] must be a bowl: a > 0, c > 0, |b| < 2 sqrt(a c)");
    }
    c.done();
  }

  {
    auto c = top.map("cost");
    s.cost.q = positive_vector(c, "q", n, Vec::Ones(n));
    s.cost.kappa1 = positive(c, "kappa1", 1.0);
    s.cost.kappa2 = positive(c, "kappa2", 1.0);
    s.cost.lambda_x = c.number_or_auto("lambda_x");
    if (s.cost.lambda_x) require(c, "lambda_x", *s.cost.lambda_x >= 0, "a number >= 0 or auto", *s.cost.lambda_x);
    s.cost.attenuation = positive(c, "attenuation", 5.0);
    s.cost.t_self = positive_vector(c, "t_self", 2 * m, Vec::Ones(2 * m));
    s.cost.t_neighbour = positive_vector(c, "t_neighbour", 2 * m, Vec::Ones(2 * m));
    c.done();
  }

  {
    auto l = top.map("learning");
    auto& L = s.learning;
    L.enabled = l.boolean("enabled", true);
    using LM = LearningSpec::Method;
    L.method = l.choice<LM>("method", {{"paper", LM::Paper}, {"certified_off_policy", LM::CertifiedOffPolicy}}, LM::Paper);
    L.compensate_neighbours = l.boolean("compensate_neighbours", true);
    {
      auto c = l.map("certification");
      L.certification.enabled = c.boolean("enabled", true);
      L.certification.period = positive(c, "period", 1.0);
      steps_of(c, "period", L.certification.period, s.time.dt);
      L.certification.radius_min = nonnegative(c, "radius_min", 1.0);
      L.certification.residual_tolerance = positive(c, "residual_tolerance", 0.2);
      L.certification.decrease_fraction = c.number("decrease_fraction", 0.9);
      require(c, "decrease_fraction", L.certification.decrease_fraction >= 0 && L.certification.decrease_fraction <= 1,
              "a number in [0, 1]", L.certification.decrease_fraction);
      L.certification.recent = positive(c, "recent", 2.0);
      L.certification.policy_trust = positive(c, "policy_trust", 0.1);
      auto& C = L.certification;
      C.start = nonnegative(c, "start", 0.0);
      C.stop = c.number("stop", std::numeric_limits<double>::infinity());
      require(c, "stop", C.stop > C.start, "a time after certification.start", C.stop);
      auto fraction = [&c](const char* key, double def, bool zero_ok) {
        const double v = c.number(key, def);
        require(c, key, (zero_ok ? v >= 0 : v > 0) && v <= 1, zero_ok ? "a number in [0, 1]" : "a number in (0, 1]", v);
        return v;
      };
      C.ready_saturation = fraction("ready_saturation", 1.0, false);
      C.unsaturated = fraction("unsaturated", 1.0, false);
      C.min_informativity = fraction("min_informativity", 0.0, true);
      C.gain_margin = fraction("gain_margin", 0.0, true);
      C.position_feedback = fraction("position_feedback", 0.0, true);
      C.damping = nonnegative(c, "damping", 0.0);
      {
        const long sb = c.integer("step_back", 0);
        require(c, "step_back", sb >= 0 && sb <= 10, "an integer in [0, 10]", static_cast<double>(sb));
        C.step_back = static_cast<int>(sb);
      }
      C.command_limit = fraction("command_limit", 0.0, true);
      C.predicted_decrease = c.boolean("predicted_decrease", false);
      C.improvement = c.boolean("improvement", false);
      c.done();
    }
    L.hand_over = l.boolean("hand_over", true);
    {
      auto r = l.map("learner");
      using B = CriticSpec::Basis;
      const std::string basis = r.text("basis", std::string("same"));
      if (basis != "same") {
        bool found = false;
        for (const auto& [name, b] : kBasisNames)
          if (name == basis) {
            L.learner.basis = b;
            found = true;
          }
        if (!found || *L.learner.basis != B::QuadraticBowl)
          r.fail("basis", "expected same or quadratic_bowl (a learner basis of its own), got '" + basis + "'");
        if (*L.learner.basis == s.critic.basis) L.learner.basis.reset();
      }
      using E = LearnerSpec::Evaluation;
      L.learner.evaluation =
          r.choice<E>("evaluation", {{"gradient_flow", E::GradientFlow}, {"least_squares", E::LeastSquares}}, E::GradientFlow);
      if (L.learner.basis) {
        L.learner.initial_weights = r.has("initial_weights") ? r.vector("initial_weights", 3) : Vec(Vec::Ones(3));
        const auto& w = L.learner.initial_weights;
        if (!(w(0) > 0 && w(2) > 0 && std::abs(w(1)) < 2.0 * std::sqrt(w(0) * w(2))))
          r.fail("initial_weights", "a quadratic_bowl learner [a, b, c] must start as a bowl: a > 0, c > 0, |b| < 2 sqrt(a c)");
      } else if (r.has("initial_weights")) {
        r.fail("initial_weights", "only with a learner basis of its own (basis: quadratic_bowl)");
      } else {
        r.raw("initial_weights");
      }
      r.done();
      if (L.method != LM::CertifiedOffPolicy && (L.learner.basis || L.learner.evaluation != E::GradientFlow))
        l.fail("learner", "a learner of its own needs method: certified_off_policy");
    }
    if (!s.critic.initial_from.empty()) load_initial_critics(s, file);
    L.window = positive(l, "window", 0.25);
    steps_of(l, "window", L.window, s.time.dt);
    L.gamma1 = l.number("gamma1", 0.65);
    L.gamma2 = l.number("gamma2", 1.70);
    if (!(L.gamma1 > 0 && L.gamma1 < 1)) l.fail("gamma1", "expected 0 < gamma1 < 1, got " + std::to_string(L.gamma1));
    if (!(L.gamma2 > 1 && L.gamma2 < 10)) l.fail("gamma2", "expected 1 < gamma2 < 10, got " + std::to_string(L.gamma2));
    L.k1 = positive(l, "k1", 1.20);
    L.k2 = positive(l, "k2", 0.18);
    L.k1_replay = positive(l, "k1_replay", 1.20);
    L.k2_replay = positive(l, "k2_replay", 0.18);
    {
      auto r = l.map("replay");
      L.replay.period = positive(r, "period", 0.05);
      steps_of(r, "period", L.replay.period, s.time.dt);
      L.replay.start = nonnegative(r, "start", 0.0);
      L.replay.stop = r.number("stop", 8.0);
      require(r, "stop", L.replay.stop > L.replay.start, "a time after replay.start", L.replay.stop);
      L.replay.capacity = static_cast<int>(r.integer("capacity", 80));
      require(r, "capacity", L.replay.capacity >= 1 && L.replay.capacity <= 100000, "an integer in 1..100000",
              L.replay.capacity);
      using S = ReplaySpec::Selection;
      L.replay.selection = r.choice<S>(
          "selection", {{"fifo", S::Fifo}, {"first", S::First}, {"informative", S::Informative}}, S::Fifo);
      L.replay.informativity_threshold = positive(r, "informativity_threshold", 1e-9);
      r.done();
    }
    {
      auto c = l.map("integrator");
      using S = CriticIntegratorSpec::Scheme;
      L.integrator.scheme = c.choice<S>("scheme", {{"proximal", S::Proximal}, {"euler", S::Euler}}, S::Proximal);
      L.integrator.alpha = c.number_or_auto("alpha");
      if (L.integrator.alpha) require(c, "alpha", *L.integrator.alpha > 0, "a number > 0 or auto", *L.integrator.alpha);
      L.integrator.alpha_cap = positive(c, "alpha_cap", 1e4);
      L.integrator.newton_iterations = static_cast<int>(c.integer("newton_iterations", 12));
      require(c, "newton_iterations", L.integrator.newton_iterations >= 1 && L.integrator.newton_iterations <= 100,
              "an integer in 1..100", L.integrator.newton_iterations);
      c.done();
    }
    {
      auto e = l.map("excitation");
      using K = ExcitationSpec::Kind;
      L.excitation.kind = e.choice<K>("kind", {{"none", K::None}, {"sines", K::Sines}}, K::None);
      if (L.excitation.kind == K::Sines) {
        L.excitation.amplitude = nonnegative(e, "amplitude");
        L.excitation.frequencies = e.vector("frequencies", -1);
        if (L.excitation.frequencies.size() == 0) e.fail("frequencies", "expected at least one frequency");
        L.excitation.stop = nonnegative(e, "stop", 8.0);
      } else {
        for (const char* key : {"amplitude", "frequencies", "stop"})
          if (e.has(key)) e.fail(key, "only meaningful with kind: sines");
          else e.raw(key);
      }
      e.done();
    }
    {
      auto h = l.map("health");
      L.health.max_weight_norm = positive(h, "max_weight_norm", 1e6);
      L.health.max_residual = positive(h, "max_residual", 1e9);
      using F = HealthSpec::Fallback;
      L.health.fallback =
          h.choice<F>("fallback", {{"last_healthy", F::LastHealthy}, {"initial", F::Initial}}, F::LastHealthy);
      h.done();
    }
    l.done();
    if (L.method == LearningSpec::Method::CertifiedOffPolicy && L.replay.selection != ReplaySpec::Selection::Fifo)
      throw ScenarioError(file, "learning.replay.selection",
                          "certified_off_policy keeps the latest windows (fifo); first and informative are not "
                          "implemented for it");
    // Fewer stored samples than weights: sigma_min stays 0 and nothing is ever identified.
    if (L.enabled && L.replay.capacity < s.learner_critic().size())
      throw ScenarioError(file, "learning.replay.capacity",
                          "the replay stack must hold at least as many samples as the critic has weights (" +
                              std::to_string(s.learner_critic().size()) + "), got " + std::to_string(L.replay.capacity));
  }

  {
    auto d = top.map("deadline");
    auto& D = s.deadline;
    D.t_p = positive(d, "t_p", 20.0);
    D.informativity_bound = d.number_or_auto("informativity_bound");
    if (D.informativity_bound)
      require(d, "informativity_bound", *D.informativity_bound >= 0, "a time >= 0 or auto", *D.informativity_bound);
    D.allocation = open_unit(d, "allocation", 0.5);
    D.theta_w = open_unit(d, "theta_w", 0.5);
    D.theta_j = open_unit(d, "theta_j", 0.5);
    if (d.has("formation_tolerance")) {
      if (d.has("residual_radius"))
        d.fail("formation_tolerance", "give residual_radius or formation_tolerance, not both (the radius follows from the tolerance)");
      D.formation_tolerance = positive(d, "formation_tolerance");
      D.residual_radius = *D.formation_tolerance * s.graph.sigma_min_h();
    } else {
      D.residual_radius = positive(d, "residual_radius", 1.0);
    }
    D.value_bound = positive(d, "value_bound", 1.0);
    D.value_rate_bound = positive(d, "value_rate_bound", 1000.0);
    D.operating_radius = positive(d, "operating_radius", 50.0);
    const double te = D.informativity_bound.value_or(s.learning.replay.stop);
    if (!(D.t_p > te + s.learning.window))
      d.fail("t_p", "the deadline must exceed bar T_E + T_max = " + std::to_string(te + s.learning.window) +
                        " s (informativity bound plus the Bellman window), got " + std::to_string(D.t_p));
    d.done();
  }

  {
    auto b = top.map("bus");
    s.bus.state_bound = positive(b, "state_bound", 1e6);
    using SA = BusSpec::SilentAgent;
    s.bus.silent_agent = b.choice<SA>("silent_agent", {{"zero", SA::Zero}, {"hold_last", SA::HoldLast}}, SA::Zero);
    s.bus.hold_limit = positive(b, "hold_limit", 1.0);
    s.bus.checkpoint_period = positive(b, "checkpoint_period", 0.5);
    b.done();
    for (int i = 0; i < N; ++i)
      if ((s.scaled_initial_state(i, 1.0).cwiseAbs().array() > s.bus.state_bound).any())
        b.fail("state_bound", "follower " + std::to_string(i + 1) + " starts outside the bound " + std::to_string(s.bus.state_bound));
  }
  {
    auto f = top.map("faults");
    const long seed = f.integer("seed", 1);
    require(f, "seed", seed >= 0, "an integer >= 0", static_cast<double>(seed));
    s.faults.seed = static_cast<std::uint64_t>(seed);
    const auto events = f.raw("events");
    if (events.IsDefined() && !events.IsNull()) {
      if (!events.IsSequence()) f.fail("events", "expected a list of fault events, got " + describe(events));
      if (events.size() > 1000) f.fail("events", std::to_string(events.size()) + " events is more than the limit of 1000");
      for (std::size_t k = 0; k < events.size(); ++k)
        read_fault_event(events[k], "faults.events[" + std::to_string(k) + "]", file, s);
      for (std::size_t k = 0; k < s.faults.process.size(); ++k)
        if (s.faults.process[k].process == ProcessFault::Process::Attacker && !s.has_attacker())
          f.fail("events", "a kill of kairos-attacker, but the scenario has no attacker (no attacks, no spoofing)");
    }
    f.done();
  }

  s.security = top.choice<bool>("security", {{"enabled", true}, {"disabled", false}}, false);

  // Cross-field checks.
  const bool gaussian = s.critic.basis == CriticSpec::Basis::Gaussian || s.critic.basis == CriticSpec::Basis::GaussianBowl;
  if (gaussian && s.critic.centres.cols() != n)
    throw ScenarioError(file, "critic.centres", "each centre needs n = " + std::to_string(n) + " coordinates");
  top.done();
  return s;
}

// A --set replaces a list; it never appends. Say so when the file's list had entries.
void warn_if_replacing_a_list(const YAML::Node& old, const YAML::Node& value, const std::string& full) {
  if (old.IsDefined() && old.IsSequence() && old.size() > 0)
    spdlog::warn("--set {}: replaces the scenario file's list of {} entr{} (a --set replaces a list, it does not append{})", full,
                 old.size(), old.size() == 1 ? "y" : "ies", value.IsSequence() ? "" : "; the new value is not even a list");
}

// Applies `path=value` to the YAML tree, creating mapping keys on the way.
void apply_override(YAML::Node node, const std::vector<std::string>& parts, std::size_t at, const YAML::Node& value,
                    const std::string& file, const std::string& full, bool warn) {
  const std::string& part = parts[at];
  const bool last = at + 1 == parts.size();
  if (node.IsSequence()) {
    char* end = nullptr;
    const long idx = std::strtol(part.c_str(), &end, 10);
    if (end == part.c_str() || *end != '\0' || idx < 0 || idx >= static_cast<long>(node.size()))
      throw ScenarioError(file, full, "--set: '" + part + "' is not an index of a list of " + std::to_string(node.size()));
    if (last) {
      if (warn) warn_if_replacing_a_list(node[static_cast<std::size_t>(idx)], value, full);
      node[static_cast<std::size_t>(idx)] = value;
    } else {
      apply_override(node[static_cast<std::size_t>(idx)], parts, at + 1, value, file, full, warn);
    }
    return;
  }
  if (!node.IsMap() && !node.IsNull() && node.IsDefined())
    throw ScenarioError(file, full, "--set: cannot descend into '" + part + "': its parent is not a mapping");
  if (last) {
    if (warn && node.IsMap()) warn_if_replacing_a_list(node[part], value, full);
    node[part] = value;
    return;
  }
  YAML::Node child = node[part];
  if (!child.IsDefined() || child.IsNull()) {
    node[part] = YAML::Node(YAML::NodeType::Map);
    child = node[part];
  }
  apply_override(child, parts, at + 1, value, file, full, warn);
}

// `warn`: say when an override replaces a list (once per run: not again for the resolved copy).
YAML::Node load_tree(const std::string& yaml, const std::string& source, const std::vector<Override>& overrides, bool warn = true) {
  YAML::Node root;
  try {
    root = YAML::Load(yaml);
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source, "", std::string("not valid YAML: ") + e.what());
  }
  for (const auto& o : overrides) {
    std::vector<std::string> parts;
    std::stringstream ss(o.path);
    for (std::string p; std::getline(ss, p, '.');) {
      if (p.empty()) throw ScenarioError(source, o.path, "--set: empty path component");
      parts.push_back(p);
    }
    YAML::Node value;
    try {
      value = YAML::Load(o.value);
    } catch (const YAML::Exception& e) {
      throw ScenarioError(source, o.path, "--set: value '" + o.value + "' is not valid YAML");
    }
    if (!root.IsMap()) throw ScenarioError(source, "", "expected a YAML mapping at the top");
    apply_override(root, parts, 0, value, source, o.path, warn);
  }
  return root;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) {
    const std::string why = std::strerror(errno);
    std::error_code ec;
    const auto abs = std::filesystem::absolute(path, ec);
    throw ScenarioError(path, "", "cannot open the scenario file " + (ec ? path : abs.lexically_normal().string()) + ": " + why);
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace

const char* attack_shape_name(AttackSpec::Shape s) {
  switch (s) {
    case AttackSpec::Shape::DecayingSinusoids: return "decaying_sinusoids";
    case AttackSpec::Shape::Constant: return "constant";
    case AttackSpec::Shape::Ramp: return "ramp";
    case AttackSpec::Shape::Random: return "random";
    case AttackSpec::Shape::Replay: return "replay";
  }
  return "?";
}

long TimeSpec::steps() const { return static_cast<long>(std::llround(horizon / dt)); }

int CriticSpec::size() const { return static_cast<int>(initial_weights.size()); }

CriticSpec Scenario::learner_critic() const {
  if (!learning.learner.basis) return critic;
  CriticSpec c;
  c.basis = *learning.learner.basis;
  c.normalisation = critic.normalisation;
  c.initial_weights = learning.learner.initial_weights;
  return c;
}

bool Scenario::separate_learner() const { return learning.learner.basis.has_value(); }

int Scenario::weight_columns() const { return critic.size() + (separate_learner() ? learner_critic().size() : 0); }

Vec Scenario::scaled_initial_state(int index, double scale) const {
  const auto& f = followers[static_cast<std::size_t>(index)];
  return leader.x0 + f.offset + scale * (f.x0 - leader.x0 - f.offset);
}

Override parse_override(const std::string& text) {
  const auto eq = text.find('=');
  if (eq == std::string::npos || eq == 0)
    throw UsageError("--set '" + text + "': expected key=value, e.g. learning.enabled=false");
  return {text.substr(0, eq), text.substr(eq + 1)};
}

namespace {
// The override that set `field` (or a part of it, or a whole section it lies in), if any.
const Override* override_of(const std::string& field_text, const std::vector<Override>& overrides) {
  if (field_text.empty()) return nullptr;
  std::string field;  // followers[0].x0 -> followers.0.x0, as a --set names it
  for (char c : field_text)
    if (c == '[') field.push_back('.');
    else if (c != ']') field.push_back(c);
  for (auto it = overrides.rbegin(); it != overrides.rend(); ++it)  // the last one wins, as when applied
    if (field == it->path || field.rfind(it->path + ".", 0) == 0 || it->path.rfind(field + ".", 0) == 0) return &*it;
  return nullptr;
}
}  // namespace

namespace {
std::string emit_resolved(YAML::Node tree, const std::string& path, std::size_t overrides);
bool names_a_relative_file(const YAML::Node& tree);
std::string resolved_header(const std::string& path, std::size_t overrides);
std::string verbatim_resolved(const std::string& path, const std::string& text) {
  return resolved_header(path, 0) + text + (text.ends_with('\n') ? "" : "\n");
}

/// parse(), with an error in a value that came from --set blamed on it.
Scenario parse_blaming_overrides(const YAML::Node& root, const std::string& source, const std::vector<Override>& overrides) {
  try {
    return parse(root, source);
  } catch (const ScenarioError& e) {
    // A value that came from the command line is blamed on it, not on the file.
    if (const Override* o = override_of(e.field(), overrides); o && e.field().find("(from --set") == std::string::npos)
      throw ScenarioError(e.file(), e.field() + " (from --set " + o->path + "=" + o->value + ")", e.message());
    throw;
  } catch (const YAML::Exception& e) {
    throw ScenarioError(source, "", std::string("malformed YAML structure: ") + e.what());
  } catch (const std::invalid_argument& e) {
    throw ScenarioError(source, "", e.what());
  }
}
}  // namespace

Scenario load_scenario_text(const std::string& yaml, const std::string& source, const std::vector<Override>& overrides) {
  return parse_blaming_overrides(load_tree(yaml, source, overrides), source, overrides);
}

Scenario load_scenario(const std::string& path, const std::vector<Override>& overrides) {
  return load_scenario_text(read_file(path), path, overrides);
}

// With no --set and no recorded attack named relative to the file, the
// resolved scenario is the file itself (its comments kept): emitting the tree
// again was half of a short kairos-sim run's scenario load (docs/benchmarks.md).
ResolvedScenario load_resolved_scenario(const std::string& path, const std::vector<Override>& overrides) {
  const std::string text = read_file(path);
  const YAML::Node root = load_tree(text, path, overrides);
  const bool verbatim = overrides.empty() && !names_a_relative_file(root);
  const YAML::Node copy = verbatim ? YAML::Node() : YAML::Clone(root);  // as it was before parse() read it
  Scenario scenario = parse_blaming_overrides(root, path, overrides);  // its errors first
  return {std::move(scenario), verbatim ? verbatim_resolved(path, text) : emit_resolved(copy, path, overrides.size())};
}

std::string resolved_scenario_yaml(const std::string& path, const std::vector<Override>& overrides) {
  const std::string text = read_file(path);
  const YAML::Node root = load_tree(text, path, overrides, false);
  if (overrides.empty() && !names_a_relative_file(root)) return verbatim_resolved(path, text);
  return emit_resolved(root, path, overrides.size());
}

std::vector<std::string> resolved_scenario_yaml_per_seed(const std::string& path, const std::vector<Override>& overrides,
                                                         const std::vector<std::uint64_t>& seeds) {
  if (seeds.empty()) return {};
  const YAML::Node tree = load_tree(read_file(path), path, overrides, false);
  std::vector<std::string> out;
  for (const auto seed : seeds) {
    YAML::Node copy = YAML::Clone(tree);
    if (!copy["faults"] || !copy["faults"].IsMap()) copy["faults"] = YAML::Node(YAML::NodeType::Map);
    copy["faults"]["seed"] = seed;
    out.push_back(emit_resolved(copy, path, overrides.size() + 1));
  }
  return out;
}

namespace {
bool names_a_relative_file(const YAML::Node& tree) {
  if (!tree.IsMap()) return false;
  const YAML::Node attacks = tree["attacks"];  // const: a missing key is an undefined node, not an error
  if (!attacks || !attacks.IsSequence()) return false;
  for (const auto& a : attacks) {
    if (!a.IsMap()) continue;
    const YAML::Node f = a["file"];
    if (f && f.IsScalar() && !f.Scalar().empty() && f.Scalar()[0] != '/') return true;
  }
  return false;
}

std::string resolved_header(const std::string& path, std::size_t overrides) {
  return std::string("# Resolved from ") + path + " with " + std::to_string(overrides) +
         " override(s); fields not written take their documented defaults.\n";
}

std::string emit_resolved(YAML::Node tree, const std::string& path, std::size_t overrides) {
  // A recorded run named relative to the scenario stays findable from the run directory.
  const auto slash = path.find_last_of('/');
  if (tree.IsMap() && tree["attacks"].IsSequence())
    for (auto a : tree["attacks"])
      if (a.IsMap() && a["file"].IsScalar()) {
        const std::string f = a["file"].Scalar();
        if (!f.empty() && f[0] != '/')
          a["file"] = (std::filesystem::absolute(slash == std::string::npos ? f : path.substr(0, slash + 1) + f)).lexically_normal().string();
      }
  YAML::Emitter out;
  out << tree;
  return resolved_header(path, overrides) + out.c_str() + "\n";
}
}  // namespace

}  // namespace kairos
