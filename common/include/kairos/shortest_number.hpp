#pragma once
// The shortest text of a double that reads back as the same double, for the
// telemetry's numbers: byte for byte what std::to_chars(first, last, v)
// writes ([charconv.to.chars]: the fewest significant digits that round-trip,
// in fixed or scientific notation, whichever is shorter, fixed on a tie).
//
// Why not std::to_chars itself: converting was most of the telemetry
// writer's thread in a kairos-sim run (docs/benchmarks.md). The digits here
// come from libfmt's Dragonbox (fmt::detail::dragonbox::to_decimal, exported
// by Debian's libfmt 9, an internal API of fmt), about a third of
// libstdc++'s conversion; the layout is written here. Where the two could
// differ (fixed notation of an integer of 16 or more digits, infinities,
// NaN, zero), it calls std::to_chars. tests/test_shortest_number.cpp holds
// it to std::to_chars over millions of values.

namespace kairos {

/// Room write_shortest needs: "-1.2345678901234567e-308" and more.
inline constexpr int kShortestNumberChars = 32;

/// Writes v's shortest round-trip text at out (kShortestNumberChars of room),
/// returns the end. Equals std::to_chars(out, out + kShortestNumberChars, v).ptr.
char* write_shortest(char* out, double v) noexcept;

}  // namespace kairos
