#pragma once
// A small dense Levenberg-Marquardt solver with a central-difference Jacobian: the
// calibration problems here have at most a few hundred parameters, so a dense normal
// matrix is cheap and the damping also takes care of gauge freedoms (e.g. a rotation
// about the turntable axis that moves the board pose and the world frame together).
#include <functional>

#include <Eigen/Core>

namespace panicle3d::calibration {

// Writes the residual vector for parameters x; must always produce the same length.
using ResidualFunction = std::function<void(const Eigen::VectorXd& x, Eigen::VectorXd* residuals)>;

struct LeastSquaresResult {
  Eigen::VectorXd x;
  double initial_cost = 0;  // sum of squared residuals at the start
  double final_cost = 0;
  int iterations = 0;
};

// Minimises |r(x)|^2 from x0. Stops after max_iterations or when a step changes the cost
// by less than relative_tolerance.
LeastSquaresResult MinimizeLeastSquares(const ResidualFunction& residuals, const Eigen::VectorXd& x0,
                                        int max_iterations = 50, double relative_tolerance = 1e-12);

}  // namespace panicle3d::calibration
