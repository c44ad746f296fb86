#pragma once
// Linear-algebra vocabulary shared by every Kairos library.
#include <Eigen/Dense>

namespace kairos {

using Vec = Eigen::VectorXd;
using Mat = Eigen::MatrixXd;

}  // namespace kairos
