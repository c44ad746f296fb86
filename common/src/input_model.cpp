#include "kairos/input_model.hpp"

#include <cmath>

#include "kairos/trig.hpp"

namespace kairos {

SmallVec input_diagonal(const InputModelSpec& spec, int index, const SmallVec& x) {
  const auto m = spec.base.size();
  if (spec.model == InputModelSpec::Model::Constant) return spec.base;
  SmallVec g(m);
  for (Eigen::Index l = 0; l < m; ++l) {
    const double arg = spec.frequency(l) * x(l) + spec.phase_step(l) * index;
    const double trig =
        spec.trig[static_cast<std::size_t>(l)] == SinusoidTerm::Kind::Sin ? trig::sin(arg) : trig::cos(arg);
    g(l) = spec.base(l) + spec.amplitude(l) * trig;
  }
  return g;
}

Vec input_diagonal_bound(const InputModelSpec& spec) {
  if (spec.model == InputModelSpec::Model::Constant) return spec.base.cwiseAbs();
  return spec.base.cwiseAbs() + spec.amplitude.cwiseAbs();
}

SmallMat velocity_channel_matrix(const SmallVec& diagonal) {
  const auto m = diagonal.size();
  SmallMat g = SmallMat::Zero(2 * m, m);
  for (Eigen::Index l = 0; l < m; ++l) g(m + l, l) = diagonal(l);
  return g;
}

}  // namespace kairos
