// Internal: Newton's method for the extrapolation step F(y) = 0 on the reduced
// Jacobian Q^T M P, its linear systems solved one of two ways:
//  - a sparse LU (linalg/umfpack_lu.h; UMFPACK applies its symmetric strategy to the
//    structurally symmetric P^T M P); with ExtrapolationOptions::reuse_factorization
//    the LU is kept while the chord steps contract fast enough;
//  - GMRES left-preconditioned by the metric Cholesky of s_k (solvers/
//    metric_cholesky.h, M ~ -G_k) with an inexact-Newton forcing term: the fast path
//    for steps too large for the quasi-Newton chord iteration, where M at the root
//    differs from -G_k too much for chord steps to contract but little enough for a
//    few tens of Krylov iterations.
// The step is globalized by an Armijo backtracking on 1/2 |F|^2. Cost per iteration:
// a Jacobian evaluation, then an LU and a solve, or the GMRES iterations (a sparse
// product and a pair of triangular solves each), and one or more values-only
// evaluations.
#ifndef SHELLSPACE_SRC_SOLVERS_EXTRAPOLATION_NEWTON_H_
#define SHELLSPACE_SRC_SOLVERS_EXTRAPOLATION_NEWTON_H_

#include <vector>

#include "model/system_evaluator.h"
#include "shellspace/extrapolation.h"
#include "shellspace/gauge.h"
#include "solvers/metric_cholesky.h"

namespace shellspace {
namespace internal {

// From y (the predictor, F evaluated there): iterates until |F|_inf over the free
// vertices reaches report->tolerance (raised to the rounding floor), filling the
// report's iterations, residuals, factorizations and message. `dofs`: the unknowns.
void SolveNewtonLu(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                   const VertexDofs& dofs, const ExtrapolationOptions& options, SystemEvaluator* evaluator,
                   Positions* y, ExtrapolationReport* report);

// The same with GMRES preconditioned by `cholesky`, which must hold the factorization
// of the metric at s_k for these `dofs` (the quasi-Newton iteration's). Returns
// whether it converged; otherwise y is its last accepted iterate (F evaluated there)
// and the report says why, for the LU to continue from.
bool SolveNewtonKrylov(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                       const VertexDofs& dofs, const ExtrapolationOptions& options, SystemEvaluator* evaluator,
                       MetricFactorization* cholesky, Positions* y, ExtrapolationReport* report);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_EXTRAPOLATION_NEWTON_H_
