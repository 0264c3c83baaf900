#include "solvers/ceres_termination.h"

namespace shellspace {
namespace internal {

Termination CeresTermination(const ceres::Solver::Summary& summary) {
  switch (summary.termination_type) {
    case ceres::CONVERGENCE:
    case ceres::USER_SUCCESS: return Termination::kStalled;
    case ceres::NO_CONVERGENCE: return Termination::kMaxIterations;
    default: return Termination::kSolverFailed;
  }
}

}  // namespace internal
}  // namespace shellspace
