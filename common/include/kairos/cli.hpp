#pragma once
// Command-line checks shared by the Kairos executables (CLI11, header-only).
#include <CLI/CLI.hpp>

#include <cmath>
#include <string>

namespace kairos {

/// A finite number >= 0; the message says what was given ("-1 is not a scaling >= 0").
inline CLI::Validator non_negative(const std::string& what) {
  return CLI::Validator(
      [what](std::string& text) -> std::string {
        std::size_t used = 0;
        double v = 0;
        try {
          v = std::stod(text, &used);
        } catch (const std::exception&) {
          used = 0;
        }
        if (used != text.size() || !std::isfinite(v) || v < 0) return "'" + text + "' is not " + what + " >= 0";
        return "";
      },
      what + " >= 0");
}

}  // namespace kairos
