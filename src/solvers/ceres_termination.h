// Internal: a Ceres solve's termination type as shellspace's Termination.
#ifndef SHELLSPACE_SRC_CERES_TERMINATION_H_
#define SHELLSPACE_SRC_CERES_TERMINATION_H_

#include <ceres/ceres.h>

#include "shellspace/termination.h"

namespace shellspace {
namespace internal {

// Why a Ceres solve that missed the caller's residual tolerance stopped (the callers
// judge convergence by their own residual, and report kConverged where it is met):
// CONVERGENCE (Ceres' function, gradient or parameter tolerance) and USER_SUCCESS are
// kStalled, NO_CONVERGENCE (iteration or time limit) kMaxIterations, FAILURE and
// USER_FAILURE kSolverFailed.
Termination CeresTermination(const ceres::Solver::Summary& summary);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CERES_TERMINATION_H_
