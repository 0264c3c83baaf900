// Internal: backtracking line search with Armijo's sufficient-decrease test, shared by
// the Newton methods.
//
// A step is tried at alpha = 1, 1/2, 1/4, ... until it is accepted or alpha falls
// below a minimum. A trial whose value is +infinity (a deformed triangle degenerates:
// the membrane energy's barrier) is rejected like any other and halved, so the search
// never leaves the domain where the energy is finite. The halvings are exact, so the
// sequence of alphas does not depend on how the minimum is written (1e-12 and 2^-40
// end the same search). Cost: one trial evaluation per alpha.
#ifndef SHELLSPACE_SRC_SOLVERS_LINE_SEARCH_H_
#define SHELLSPACE_SRC_SOLVERS_LINE_SEARCH_H_

#include <cmath>
#include <limits>

namespace shellspace {
namespace internal {

// Armijo's constant: the fraction of the linear model's decrease a step must achieve.
constexpr double kArmijoFraction = 1e-4;

// The slack of 64 ulps of |value| by which a trial may exceed the Armijo bound: a
// decrease below the value's rounding is not seen in it, and such steps are accepted.
inline double RoundingSlack(double value) { return 64 * std::numeric_limits<double>::epsilon() * std::abs(value); }

// Armijo's test with the barrier: trial_value is finite and at most
// value + kArmijoFraction alpha slope + slack (slope: the directional derivative at
// alpha = 0, negative for a descent direction).
inline bool SufficientDecrease(double trial_value, double value, double slope, double alpha, double slack) {
  return std::isfinite(trial_value) && trial_value <= value + kArmijoFraction * alpha * slope + slack;
}

// Tries alpha = 1, 1/2, 1/4, ... while alpha >= min_step; returns the first alpha for
// which accept(alpha) is true, or 0 if there is none.
template <typename Accept>
double Backtrack(double min_step, const Accept& accept) {
  for (double alpha = 1.0; alpha >= min_step; alpha *= 0.5)
    if (accept(alpha)) return alpha;
  return 0.0;
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_LINE_SEARCH_H_
