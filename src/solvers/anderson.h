// Internal: the quasi-Newton iteration for the extrapolation step F(y) = 0: an
// Anderson-accelerated chord iteration on the metric at s_k.
//
// At s_{k+1} = s_k the mixed Hessian is minus the Hessian of W[s_k, .] there (d1 W and
// d2 W vanish on the diagonal s~ = s, so d1 d2 W = -d2 d2 W): M(s_k) = -G_k with G_k
// the metric at s_k, symmetric positive definite once the gauge is removed. The
// iteration z <- z + g(z), g = (P^T G_k P)^{-1} P^T F (the chord step of the linear
// model M ~ -G_k), is accelerated by Anderson mixing over the last kAndersonDepth
// steps (type II: z <- z + g - (dZ + dG) gamma, gamma minimizing |g - dG gamma|).
// One Jacobian (at s_k, not at the unknown), one sparse Cholesky (CHOLMOD
// supernodal, half an LU's flops and far faster), then one values-only evaluation and
// one pair of triangular solves per iteration.
#ifndef SHELLSPACE_SRC_SOLVERS_ANDERSON_H_
#define SHELLSPACE_SRC_SOLVERS_ANDERSON_H_

#include <vector>

#include "model/system_evaluator.h"
#include "shellspace/extrapolation.h"
#include "shellspace/gauge.h"
#include "solvers/metric_cholesky.h"

namespace shellspace {
namespace internal {

// Returns true if it converged; otherwise y is its best iterate (F evaluated there) and
// Newton takes over. *factorized says whether `cholesky` holds the metric at s_k for
// `dofs` (for Newton-Krylov's preconditioner).
bool SolveMetricAnderson(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                         const VertexDofs& dofs, const ExtrapolationOptions& options, SystemEvaluator* evaluator,
                         MetricFactorization* cholesky, Positions* y, ExtrapolationReport* report, bool* factorized);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_ANDERSON_H_
