// Telemetry helpers: round-trip number format and the streaming histogram.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <unistd.h>
#include <limits>
#include <random>

#include "kairos/scenario.hpp"

#include "kairos/telemetry.hpp"

using namespace kairos;

TEST(Telemetry, NumbersReadBackToTheSameDouble) {
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(-1e6, 1e6);
  for (int k = 0; k < 10000; ++k) {
    const double v = u(rng) * std::pow(10.0, static_cast<int>(rng() % 40) - 20);
    std::string s;
    append_number(s, v);
    EXPECT_EQ(std::stod(s), v) << s;
  }
}

namespace {
StepRecord record_of(long k, int followers) {
  StepRecord r;
  r.k = k;
  r.t = 0.01 * static_cast<double>(k);
  r.leader = Vec::Constant(2, std::sin(r.t));
  for (int i = 0; i < followers; ++i) {
    FollowerRecord f;
    f.x = Vec::Constant(2, r.t * (i + 1));
    f.command = f.attack = f.disturbance = Vec::Zero(1);
    f.chi = Vec::Constant(2, k % 3 == 0 ? std::numeric_limits<double>::quiet_NaN() : 1.0 / (k + 1));
    f.weights = Vec::Constant(3, 0.25);  // repeats row after row: the kept text must stay right
    f.residual = k % 2 ? -0.0 : 1e300;
    f.sigma_min = 1e-5;
    f.handovers = k / 1000;
    f.cost = static_cast<double>(k) * 1e6;  // whole numbers printed as doubles, not counts (1e+06)
    r.followers.push_back(f);
  }
  return r;
}
// The row as the synchronous writer printed it: every number by append_number, counts by to_string.
std::string row_text(const StepRecord& r) {
  std::string line;
  append_number(line, r.t);
  auto vec = [&](const Vec& v) {
    for (Eigen::Index c = 0; c < v.size(); ++c) line += ',', append_number(line, v(c));
  };
  vec(r.leader);
  for (const auto& f : r.followers) {
    vec(f.x), vec(f.command), vec(f.attack), vec(f.disturbance), vec(f.chi), vec(f.weights);
    line += ',', append_number(line, f.residual);
    line += ',', append_number(line, f.sigma_min);
    line += ',' + std::to_string(f.handovers) + ',';
    append_number(line, f.cost);
  }
  return line;
}
std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);) out.push_back(l);
  return out;
}
}  // namespace

TEST(TelemetryWriter, EveryRowInOrderAsTheSynchronousFormatWroteIt) {
  const std::string path = ::testing::TempDir() + "/kairos-telemetry-" + std::to_string(::getpid()) + ".csv";
  const long rows = 9000;  // more than the queue holds, so write() must wait for the thread
  {
    TelemetryWriter w(path, 2, 2, 1, 3);
    for (long k = 0; k < 100; ++k) w.write(record_of(k, 2));
    w.flush();  // flushed rows are in the file while the writer is open
    EXPECT_EQ(lines_of(path).size(), 101u);
    for (long k = 100; k < rows; ++k) w.write(record_of(k, 2));
    w.close();
    EXPECT_THROW(w.write(record_of(0, 2)), std::runtime_error);  // closed
  }
  const auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), static_cast<std::size_t>(rows + 1));
  for (long k = 0; k < rows; ++k) ASSERT_EQ(lines[static_cast<std::size_t>(k + 1)], row_text(record_of(k, 2))) << "row " << k;
  std::remove(path.c_str());
}

// A record that does not fit the header is refused where it is written, and
// the rows around it are written as they came.
TEST(TelemetryWriter, ARecordThatDoesNotFitTheHeaderIsRefused) {
  const std::string path = ::testing::TempDir() + "/kairos-telemetry-width-" + std::to_string(::getpid()) + ".csv";
  {
    TelemetryWriter w(path, 2, 2, 1, 3);
    w.write(record_of(0, 2));
    StepRecord wrong = record_of(1, 2);
    wrong.followers[1].chi = Vec::Zero(3);
    EXPECT_THROW(w.write(wrong), std::logic_error);
    wrong = record_of(1, 2);
    wrong.followers[0].weights = Vec::Zero(2);
    EXPECT_THROW(w.write(wrong), std::logic_error);
    wrong = record_of(1, 2);
    wrong.leader = Vec::Zero(1);
    EXPECT_THROW(w.write(wrong), std::logic_error);
    EXPECT_THROW(w.write(record_of(1, 3)), std::logic_error);
    w.write(record_of(1, 2));
    w.close();
  }
  const auto lines = lines_of(path);
  ASSERT_EQ(lines.size(), 3u);
  EXPECT_EQ(lines[1], row_text(record_of(0, 2)));
  EXPECT_EQ(lines[2], row_text(record_of(1, 2)));
  std::remove(path.c_str());
}

TEST(TelemetryWriter, AFailedWriteIsThrownNotLost) {
  if (!std::ifstream("/dev/full")) GTEST_SKIP() << "no /dev/full";
  TelemetryWriter w("/dev/full", 1, 2, 1, 3);
  bool thrown = false;
  try {
    for (long k = 0; k < 20000 && !thrown; ++k) w.write(record_of(k, 1));
    w.flush();
  } catch (const std::runtime_error& e) {
    thrown = std::string(e.what()).find("/dev/full") != std::string::npos;
  }
  EXPECT_TRUE(thrown);
  EXPECT_THROW(w.close(), std::runtime_error);  // the error stays until the writer is closed
}

TEST(StreamingHistogram, QuantilesMatchTheSortedSampleWithinOneBin) {
  std::mt19937 rng(9);
  std::exponential_distribution<double> e(1.0);
  StreamingHistogram h(0.01, 50.0);
  std::vector<double> v;
  for (int k = 0; k < 20000; ++k) {
    const double x = e(rng);
    v.push_back(x);
    h.add(x);
  }
  std::sort(v.begin(), v.end());
  for (double q : {0.5, 0.9, 0.99}) {
    const double exact = v[static_cast<std::size_t>(std::ceil(q * v.size())) - 1];
    EXPECT_LE(h.quantile(q), exact) << q;
    EXPECT_GT(h.quantile(q), exact - 0.01) << q;
  }
  EXPECT_EQ(h.max(), v.back());
  EXPECT_EQ(h.count(), 20000);
  h.add(1e9);  // overflow bin reports the maximum
  EXPECT_EQ(h.quantile(1.0), 1e9);
  EXPECT_TRUE(std::isnan(StreamingHistogram(1, 10).quantile(0.5)));
  StreamingHistogram ages(1.0, 100.0);  // integer data: exact
  for (int a : {0, 0, 0, 1, 0, 2, 0, 0, 0, 0}) ages.add(a);
  EXPECT_EQ(ages.quantile(0.5), 0.0);
  EXPECT_EQ(ages.quantile(0.95), 2.0);
}

// A follower whose command has not arrived yet (real time, first period) is
// recorded with NaN chi, weights, residual and sigma: "not reported", not an
// error. Infinities anywhere, and NaN in the plant's own columns, are errors.
TEST(RunStatistics, NotReportedIsNotNonFiniteButInfinityIs) {
  const auto s = load_scenario(std::string(KAIROS_SOURCE_DIR) + "/deploy/scenarios/paper-baseline.yaml");
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto record = [&](double chi, double sigma, double x) {
    StepRecord r;
    r.leader = Vec::Zero(s.n);
    for (int i = 0; i < s.followers_count(); ++i) {
      FollowerRecord f{Vec::Constant(s.n, 0.1), Vec::Zero(s.m), Vec::Zero(s.m), Vec::Zero(s.m),
                       Vec::Constant(s.n, chi), Vec::Constant(s.critic.size(), chi), nan, sigma, 0};
      f.x(0) = x;
      r.followers.push_back(f);
    }
    return r;
  };
  RunStatistics quiet(s, 0.0);
  auto r1 = record(nan, nan, 0.1);
  quiet.add(r1);
  EXPECT_EQ(quiet.nonfinite_values(), 0);
  RunStatistics loud(s, 0.0);
  auto r2 = record(0.0, inf, 0.1);
  loud.add(r2);
  EXPECT_EQ(loud.nonfinite_values(), s.followers_count());
  RunStatistics broken(s, 0.0);
  auto r3 = record(0.0, 1.0, nan);
  broken.add(r3);
  EXPECT_EQ(broken.nonfinite_values(), s.followers_count());
}
