// Telemetry helpers: round-trip number format and the streaming histogram.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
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
