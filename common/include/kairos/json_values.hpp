#pragma once
// Numbers and vectors as summary.json writes them: a non-finite number is
// null (JSON has no NaN or infinity), a vector an array.
#include <nlohmann/json.hpp>

#include <cmath>

#include "kairos/linalg.hpp"

namespace kairos {

inline nlohmann::json to_json(const Vec& v) {
  auto a = nlohmann::json::array();
  for (Eigen::Index k = 0; k < v.size(); ++k) a.push_back(v(k));
  return a;
}

inline nlohmann::json number_or_null(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

}  // namespace kairos
