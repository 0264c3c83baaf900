// Internal: the canonical formulation of the extrapolation step F(y) = 0 as a Ceres
// least-squares problem: one residual block per free vertex (F's 3 entries there, over
// the blocks of the vertices it couples to), all elements evaluated once per point
// (an EvaluationCallback), solved by Levenberg-Marquardt with a huge trust region (the
// Gauss-Newton step) on sparse normal equations (CHOLMOD through Ceres).
//
// Cost per iteration: a Jacobian evaluation and a sparse Cholesky of J^T J.
#ifndef SHELLSPACE_SRC_CALCULUS_EXTRAPOLATION_CERES_H_
#define SHELLSPACE_SRC_CALCULUS_EXTRAPOLATION_CERES_H_

#include <vector>

#include "model/system_evaluator.h"
#include "shellspace/extrapolation.h"
#include "shellspace/gauge.h"

namespace shellspace {
namespace internal {

// From y (the predictor, F evaluated there): Ceres until |F|_inf over the free vertices
// reaches report->tolerance (raised to the rounding floor once Ceres has the Jacobian).
void SolveStepCeres(const std::vector<bool>& fixed, const VertexDofs& dofs, const ExtrapolationOptions& options,
                    SystemEvaluator* evaluator, Positions* y, ExtrapolationReport* report);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CALCULUS_EXTRAPOLATION_CERES_H_
