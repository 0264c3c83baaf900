// shellspace/termination.h
//
// Why a solve stopped: one enum for the reports of every operation (interpolation,
// extrapolation, shooting, transport, the geodesic triangle), next to the report's
// `converged` flag and its one-line `message` (which adds the numbers). A compound
// operation (Shoot, a parallelogram, Transport) reports the termination of the first
// solve that did not converge, or kConverged.
#ifndef SHELLSPACE_TERMINATION_H_
#define SHELLSPACE_TERMINATION_H_

namespace shellspace {

// Why a solve stopped (see the top).
enum class Termination {
  // Converged: the residual is at most the requested tolerance (also when nothing was
  // left to solve, e.g. K = 1 or a predictor that already satisfies it).
  kConverged,
  // Converged: the residual is above the requested tolerance but within its rounding
  // floor, the level below which rounding of the unknowns hides it (interpolation.h,
  // extrapolation.h).
  kRoundingFloor,
  // The residual stopped decreasing: Newton's full steps near the tolerance no longer
  // halve it (converged if within 10 times the tolerance), or the quasi-Newton
  // iteration stops improving (it hands over to Newton), or Ceres stops on its own
  // function, gradient or parameter tolerance before the residual tolerance.
  kStalled,
  // The iteration limit was reached.
  kMaxIterations,
  // The time limit of the call was reached (InterpolationOptions::time_limit_seconds).
  kTimeLimit,
  // No step along the search direction decreases the merit function.
  kLineSearchFailed,
  // The residual reached its rounding floor, but the energy still decreased along
  // Newton's direction (so that iterate was no minimum), and then the line search
  // failed: no iterate is verified.
  kRoundingFloorUnverified,
  // The linear system is singular or not positive definite.
  kSingular,
  // A degenerate triangle: the energy or the residual is not finite where the solve
  // starts or at every shortened step.
  kDegenerate,
  // Extrapolation's quasi-Newton: the gauge triangle of the predictor is rotated
  // against s_k's (it hands over to Newton).
  kGaugeRotated,
  // Ceres reported a failure of its own (its message says which).
  kSolverFailed,
};

}  // namespace shellspace

#endif  // SHELLSPACE_TERMINATION_H_
