#include "kairos/shortest_number.hpp"

#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>

#include <fmt/format.h>

namespace kairos {

namespace {

constexpr char kTwoDigits[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/// The decimal digits of s (no leading zeros) at out; returns their count.
int write_digits(char* out, std::uint64_t s) {
  char buf[20];
  char* p = buf + sizeof buf;
  while (s >= 100) {
    const auto two = static_cast<unsigned>(s % 100);
    s /= 100;
    p -= 2;
    std::memcpy(p, kTwoDigits + 2 * two, 2);
  }
  if (s >= 10) {
    p -= 2;
    std::memcpy(p, kTwoDigits + 2 * s, 2);
  } else {
    *--p = static_cast<char>('0' + s);
  }
  const auto n = static_cast<int>(buf + sizeof buf - p);
  std::memcpy(out, p, static_cast<std::size_t>(n));
  return n;
}

char* fallback(char* out, double v) { return std::to_chars(out, out + kShortestNumberChars, v).ptr; }

}  // namespace

char* write_shortest(char* out, double v) noexcept {
#if defined(FMT_VERSION) && FMT_VERSION >= 70000
  if (!std::isfinite(v) || v == 0) return fallback(out, v);
  const auto decimal = fmt::detail::dragonbox::to_decimal(std::fabs(v));  // |v| = s 10^e, s shortest
  char digits[20];
  const int n = write_digits(digits, decimal.significand);
  const int e = decimal.exponent;
  const int exp10 = e + n - 1;  // scientific: d.ddd e exp10
  const int abs_exp10 = exp10 < 0 ? -exp10 : exp10;
  const int scientific_length = n + (n > 1 ? 1 : 0) + 2 + (abs_exp10 >= 100 ? 3 : 2);
  const int fixed_length = e >= 0 ? n + e : (n + e > 0 ? n + 1 : 2 - e);
  char* p = out;
  if (std::signbit(v)) *p++ = '-';
  if (fixed_length <= scientific_length) {
    if (e >= 0) {
      // An integer of 16 digits or more may not be s 10^e exactly; to_chars
      // has its own rule for those.
      if (n + e > 15) return fallback(out, v);
      std::memcpy(p, digits, static_cast<std::size_t>(n));
      std::memset(p + n, '0', static_cast<std::size_t>(e));
      return p + n + e;
    }
    if (n + e > 0) {  // ddd.ddd
      const int whole = n + e;
      std::memcpy(p, digits, static_cast<std::size_t>(whole));
      p[whole] = '.';
      std::memcpy(p + whole + 1, digits + whole, static_cast<std::size_t>(n - whole));
      return p + n + 1;
    }
    const int zeros = -(n + e);  // 0.000ddd
    *p++ = '0', *p++ = '.';
    std::memset(p, '0', static_cast<std::size_t>(zeros));
    std::memcpy(p + zeros, digits, static_cast<std::size_t>(n));
    return p + zeros + n;
  }
  *p++ = digits[0];
  if (n > 1) {
    *p++ = '.';
    std::memcpy(p, digits + 1, static_cast<std::size_t>(n - 1));
    p += n - 1;
  }
  *p++ = 'e';
  *p++ = exp10 < 0 ? '-' : '+';
  if (abs_exp10 >= 100) {
    *p++ = static_cast<char>('0' + abs_exp10 / 100);
    std::memcpy(p, kTwoDigits + 2 * (abs_exp10 % 100), 2);
  } else {
    std::memcpy(p, kTwoDigits + 2 * abs_exp10, 2);
  }
  return p + 2;
#else
  return fallback(out, v);
#endif
}

}  // namespace kairos
