#include "shellspace/termination.h"

namespace shellspace {

std::string TerminationName(Termination termination) {
  switch (termination) {
    case Termination::kConverged: return "converged";
    case Termination::kRoundingFloor: return "rounding_floor";
    case Termination::kStalled: return "stalled";
    case Termination::kMaxIterations: return "max_iterations";
    case Termination::kLineSearchFailed: return "line_search_failed";
    case Termination::kRoundingFloorUnverified: return "rounding_floor_unverified";
    case Termination::kSingular: return "singular";
    case Termination::kDegenerate: return "degenerate";
    case Termination::kGaugeRotated: return "gauge_rotated";
    case Termination::kSolverFailed: return "solver_failed";
  }
  return "unknown";
}

}  // namespace shellspace
