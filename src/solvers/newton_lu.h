// Internal: Newton's method for the extrapolation step F(y) = 0 with a sparse LU
// (linalg/umfpack_lu.h) of the reduced Jacobian Q^T M P.
//
// UMFPACK applies its symmetric strategy to the structurally symmetric P^T M P.
// The step is globalized by an Armijo backtracking on 1/2 |F|^2; with
// ExtrapolationOptions::reuse_factorization the LU is kept while the chord steps
// contract fast enough. Cost per iteration: a Jacobian evaluation and an LU (without
// reuse), a solve and one or more values-only evaluations.
#ifndef SHELLSPACE_SRC_SOLVERS_NEWTON_LU_H_
#define SHELLSPACE_SRC_SOLVERS_NEWTON_LU_H_

#include <vector>

#include "model/system_evaluator.h"
#include "shellspace/extrapolation.h"
#include "shellspace/gauge.h"

namespace shellspace {
namespace internal {

// From y (the predictor, F evaluated there): iterates until |F|_inf over the free
// vertices reaches report->tolerance (raised to the rounding floor), filling the
// report's iterations, residuals, factorizations and message. `dofs`: the unknowns.
void SolveNewtonLu(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                   const VertexDofs& dofs, const ExtrapolationOptions& options, SystemEvaluator* evaluator,
                   Positions* y, ExtrapolationReport* report);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_NEWTON_LU_H_
