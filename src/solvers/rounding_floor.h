// Internal: the rounding floor of a residual computed in double precision, the level
// below which its value is rounding noise and a solver's stopping test says nothing.
//
// Two sources, the floor being the larger:
// - the residual's own rounding: GradientRoundingFloor(s) = 1e3 eps s, with s the
//   largest sum of the absolute contributions to one residual entry (the elements'
//   gradients cancel to far less than their size near a solution);
// - the rounding of the unknowns: moving each unknown x_j by its rounding error eps |x_j|
//   moves residual entry i by up to eps sum_j |A_ij| |x_j| (A the residual's Jacobian,
//   the Hessian for a gradient); UnknownRoundingFloor(max_i sum_j |A_ij| |x_j|) is twice
//   that. It dominates where |A| is large against the residual (stiff bending, tiny
//   deformations, near-degenerate triangles).
#ifndef SHELLSPACE_SRC_SOLVERS_ROUNDING_FLOOR_H_
#define SHELLSPACE_SRC_SOLVERS_ROUNDING_FLOOR_H_

#include <cmath>
#include <limits>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace shellspace {
namespace internal {

inline double GradientRoundingFloor(double contribution_scale) {
  return 1e3 * std::numeric_limits<double>::epsilon() * contribution_scale;
}

// `max_row_sum`: max_i sum_j |A_ij| |x_j| over the residual's entries that are tested.
inline double UnknownRoundingFloor(double max_row_sum) {
  return 2 * std::numeric_limits<double>::epsilon() * max_row_sum;
}

// UnknownRoundingFloor for a symmetric A given by its upper triangle, over all rows;
// `magnitude[j]`: |x_j| (or a bound of it). O(nnz).
inline double UpperSymmetricRoundingFloor(const Eigen::SparseMatrix<double>& upper, const Eigen::VectorXd& magnitude) {
  Eigen::VectorXd row_sum = Eigen::VectorXd::Zero(magnitude.size());
  for (int j = 0; j < upper.outerSize(); ++j)
    for (Eigen::SparseMatrix<double>::InnerIterator it(upper, j); it; ++it) {
      const double h = std::abs(it.value());
      row_sum[it.row()] += h * magnitude[j];
      if (it.row() != j) row_sum[j] += h * magnitude[it.row()];
    }
  return UnknownRoundingFloor(row_sum.size() ? row_sum.maxCoeff() : 0.0);
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_ROUNDING_FLOOR_H_
