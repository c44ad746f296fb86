#pragma once
// Linear-algebra vocabulary shared by every Kairos library.
//
//   Vec, Mat            dynamic size on the heap: critic weights and features
//                       (K up to 512), replay matrices, stacked states.
//   SmallVec, SmallMat  one agent's own dimensions (x_i, chi_i in R^n,
//                       u_i in R^m, G_ii in R^{n x m}, B_i in R^{n x 2m};
//                       n = 2m <= kMaxStateDim): dynamic size, storage
//                       inline, so that a control or plant step allocates
//                       nothing (tests/test_allocations.cpp).
//
// A SmallVec converts to and from a Vec by copy. Passing a SmallVec where a
// `const Vec&` is expected makes a heap temporary: the step path takes and
// returns the Small types.
#include <Eigen/Dense>

namespace kairos {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

/// The largest state dimension n of a follower (scenario.cpp refuses more).
inline constexpr int kMaxStateDim = 16;
using SmallVec = Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, kMaxStateDim, 1>;
using SmallMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::ColMajor, kMaxStateDim, kMaxStateDim>;

}  // namespace kairos
