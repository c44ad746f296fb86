#pragma once
// Input matrices of the followers: g_i(x_i) for the secure command and the
// attack, d_i(x_i) for the disturbance. Both are known to the agents (the
// paper's policy needs g_i, its adversary estimates need d_i); only the drift
// f_i and the signals omega_i, u_ai stay hidden in the plant.
//
// Kairos followers have a position/velocity state x = col(p, v), p, v in R^m,
// n = 2m, and inputs acting on the velocity channel:
//
//   g_i(x_i) = col(0_{m x m}, diag(g_i1(x_i), ..., g_im(x_i)))
//
// so an input matrix is described by its diagonal. Models:
//   constant:      g_il = base_l
//   paper_planar:  g_il = base_l + amplitude_l * trig_l(frequency_l * p_il + phase_step_l * (i-1))
//                  (Section VI: base (1, 0.95), amplitude 0.08, frequency
//                  (0.30, 0.25), phase_step (0.20, -0.20), trig (cos, sin)).
#include <string>
#include <vector>

#include "kairos/linalg.hpp"
#include "kairos/signals.hpp"

namespace kairos {

struct InputModelSpec {
  enum class Model { Constant, PaperPlanar };
  Model model = Model::Constant;
  Vec base;        ///< m
  Vec amplitude;   ///< m (paper_planar)
  Vec frequency;   ///< m (paper_planar)
  Vec phase_step;  ///< m (paper_planar)
  std::vector<SinusoidTerm::Kind> trig;  ///< m (paper_planar)
};

/// Diagonal of the input matrix of follower `index` (0-based) at state x.
SmallVec input_diagonal(const InputModelSpec& spec, int index, const SmallVec& x);

/// max over every state and follower of |g_il|: |base_l| (+ |amplitude_l| for paper_planar).
Vec input_diagonal_bound(const InputModelSpec& spec);

/// col(0_{m x m}, diag(d)) as an n x m matrix, n = 2m.
SmallMat velocity_channel_matrix(const SmallVec& diagonal);

}  // namespace kairos
