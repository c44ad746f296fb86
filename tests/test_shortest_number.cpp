// write_shortest against its oracle, std::to_chars(first, last, double): the
// same bytes for every value tried, in every branch (fixed with a point
// inside, 0.000ddd, integers with zeros after the digits, scientific with two
// and three exponent digits, the fallbacks).
#include "kairos/shortest_number.hpp"

#include <gtest/gtest.h>

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>
#include <string>

namespace kairos {
namespace {

std::string oracle(double v) {
  char buf[kShortestNumberChars];
  return {buf, std::to_chars(buf, buf + sizeof buf, v).ptr};
}

std::string ours(double v) {
  char buf[kShortestNumberChars];
  return {buf, write_shortest(buf, v)};
}

// Counts the values whose text differs, and reports the first few.
struct Agreement {
  long tried = 0, differing = 0;
  void check(double v) {
    ++tried;
    if (ours(v) == oracle(v)) return;
    if (++differing <= 5) ADD_FAILURE() << "bits " << std::hex << std::bit_cast<std::uint64_t>(v) << ": write_shortest \""
                                        << ours(v) << "\", std::to_chars \"" << oracle(v) << "\"";
  }
  void check_both_signs(double v) { check(v), check(-v); }
};

TEST(ShortestNumber, EqualsToCharsOnEveryBitPattern) {  // uniform over the encodings: every exponent alike
  Agreement a;
  std::mt19937_64 bits(20261218);
  for (int k = 0; k < 2'000'000; ++k) a.check(std::bit_cast<double>(bits()));
  EXPECT_EQ(a.differing, 0) << "of " << a.tried;
}

TEST(ShortestNumber, EqualsToCharsOnTelemetryLikeValues) {  // states, commands, weights: O(1e-20..1e20)
  Agreement a;
  std::mt19937_64 g(7);
  std::normal_distribution<double> normal(0.0, 3.0);
  std::uniform_int_distribution<int> decade(-20, 20);
  for (int k = 0; k < 2'000'000; ++k) a.check(normal(g) * std::pow(10.0, decade(g)));
  // Short decimals, as a step's time or a scenario's numbers: 0.01 k, k/8.
  for (int k = 0; k < 200'000; ++k) a.check_both_signs(0.01 * k), a.check_both_signs(k / 8.0);
  EXPECT_EQ(a.differing, 0) << "of " << a.tried;
}

TEST(ShortestNumber, EqualsToCharsAtEveryPowerOfTenAndItsNeighbours) {  // where fixed and scientific trade places
  Agreement a;
  for (int p = -324; p <= 308; ++p) {
    const double v = std::pow(10.0, p);
    for (double u : {v, std::nextafter(v, 0.0), std::nextafter(v, INFINITY), 1.5 * v, 2.5 * v, 9.999 * v, 123.456 * v})
      if (std::isfinite(u)) a.check_both_signs(u);
  }
  EXPECT_EQ(a.differing, 0) << "of " << a.tried;
}

TEST(ShortestNumber, EqualsToCharsOnIntegersAndTheFallbacks) {
  Agreement a;
  for (int k = 0; k <= 100'000; ++k) a.check_both_signs(k), a.check_both_signs(1000.0 * k);
  for (int p = 0; p <= 1023; ++p) a.check_both_signs(std::ldexp(1.0, p)), a.check_both_signs(std::ldexp(3.0, p));
  // 15, 16 and 17 digits before the point (fixed wins until 1e21 or so)
  std::mt19937_64 g(3);
  std::uniform_real_distribution<double> mantissa(1.0, 10.0);
  for (int p = 13; p <= 23; ++p)
    for (int k = 0; k < 20'000; ++k) a.check_both_signs(std::round(mantissa(g) * std::pow(10.0, p)));
  const double edges[] = {0.0,
                          std::numeric_limits<double>::min(),
                          std::numeric_limits<double>::denorm_min(),
                          std::numeric_limits<double>::max(),
                          std::numeric_limits<double>::epsilon(),
                          std::numeric_limits<double>::infinity(),
                          std::nextafter(std::numeric_limits<double>::min(), 0.0),
                          5e-324 * 12345};
  for (double v : edges) a.check_both_signs(v);
  EXPECT_EQ(a.differing, 0) << "of " << a.tried;
  EXPECT_EQ(ours(std::nan("")), oracle(std::nan("")));
  EXPECT_EQ(ours(-0.0), "-0");
}

TEST(ShortestNumber, ReadsBackAsTheSameDouble) {  // the property the telemetry needs, checked apart from the oracle
  std::mt19937_64 bits(11);
  for (int k = 0; k < 200'000; ++k) {
    const double v = std::bit_cast<double>(bits());
    if (!std::isfinite(v)) continue;
    const std::string text = ours(v);
    double back = 0;
    ASSERT_EQ(std::from_chars(text.data(), text.data() + text.size(), back).ec, std::errc()) << text;
    ASSERT_EQ(std::bit_cast<std::uint64_t>(back), std::bit_cast<std::uint64_t>(v)) << text;
  }
}

}  // namespace
}  // namespace kairos
