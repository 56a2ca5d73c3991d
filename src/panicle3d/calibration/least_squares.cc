#include "panicle3d/calibration/least_squares.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Cholesky>

namespace panicle3d::calibration {

LeastSquaresResult MinimizeLeastSquares(const ResidualFunction& residuals, const Eigen::VectorXd& x0,
                                        int max_iterations, double relative_tolerance) {
  LeastSquaresResult result;
  result.x = x0;
  Eigen::VectorXd r;
  residuals(result.x, &r);
  double cost = r.squaredNorm();
  result.initial_cost = cost;
  const Eigen::Index n = x0.size();
  double lambda = 1e-3;
  Eigen::MatrixXd J(r.size(), n);
  Eigen::VectorXd plus, minus;
  for (int iteration = 0; iteration < max_iterations; ++iteration) {
    result.iterations = iteration + 1;
    for (Eigen::Index j = 0; j < n; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(result.x(j)));
      Eigen::VectorXd x = result.x;
      x(j) += h;
      residuals(x, &plus);
      x(j) -= 2 * h;
      residuals(x, &minus);
      J.col(j) = (plus - minus) / (2 * h);
    }
    const Eigen::MatrixXd JtJ = J.transpose() * J;
    const Eigen::VectorXd Jtr = J.transpose() * r;
    bool improved = false;
    for (int attempt = 0; attempt < 12 && !improved; ++attempt) {
      Eigen::MatrixXd A = JtJ;
      A.diagonal() += lambda * (JtJ.diagonal().array() + 1e-9).matrix();
      const Eigen::VectorXd step = -A.ldlt().solve(Jtr);
      const Eigen::VectorXd candidate = result.x + step;
      Eigen::VectorXd r_candidate;
      residuals(candidate, &r_candidate);
      const double candidate_cost = r_candidate.squaredNorm();
      if (std::isfinite(candidate_cost) && candidate_cost < cost) {
        const double change = cost - candidate_cost;
        result.x = candidate;
        r = r_candidate;
        cost = candidate_cost;
        lambda = std::max(lambda / 10, 1e-12);
        improved = true;
        if (change <= relative_tolerance * cost) {
          result.final_cost = cost;
          return result;
        }
      } else {
        lambda *= 10;
      }
    }
    if (!improved) break;
  }
  result.final_cost = cost;
  return result;
}

}  // namespace panicle3d::calibration
