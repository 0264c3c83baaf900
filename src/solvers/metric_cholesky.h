// Internal: the sparse Cholesky factorization of the extrapolation step's reduced metric
// P^T G_k P, G_k = -M(s_k, s_k) (model/system_evaluator.h's blocks at rest), for the
// quasi-Newton iteration (solvers/anderson.h).
//
// A CHOLMOD supernodal Cholesky (linalg/supernodal_cholesky.h), its ordering and
// symbolic analysis kept over the steps of a shot path while the DOF pattern (gauge vertices, fixed vertices) stays the
// same. The matrix is assembled straight into the factor's order (a postordered fill-reducing vertex order,
// postordered), lower triangle only, which CHOLMOD factorizes as it stands: no permuted transposes of the matrix at the
// analysis or per factorization. Right-hand sides and solutions are in the DOF order of `dofs`. Cost: the ordering and
// analysis once per DOF pattern, then per factorization the assembly (linear in the blocks) and the numeric
// factorization; solves on the evaluator's threads.
#ifndef SHELLSPACE_SRC_SOLVERS_METRIC_CHOLESKY_H_
#define SHELLSPACE_SRC_SOLVERS_METRIC_CHOLESKY_H_

#include <vector>

#include <Eigen/Core>

#include "linalg/supernodal_cholesky.h"
#include "model/system_evaluator.h"
#include "model/system_structure.h"
#include "shellspace/gauge.h"

namespace shellspace {
namespace internal {

class MetricFactorization {
 public:
  // `ordering`: the fill-reducing order of the vertex graph (kAmd, kMetis or
  // kNestedDissection); `num_threads`: the solves' threads.
  MetricFactorization(CholeskyOrdering ordering, int num_threads)
      : ordering_(ordering), cholesky_({CholeskyOrdering::kNatural, false, true, num_threads, true}) {}

  bool Factorize(const SystemStructure& structure, const VertexDofs& dofs, const SystemEvaluator& evaluator);

  // (P^T G_k P)^{-1} b, by the triangular solves of linalg/supernodal_solve.h (the
  // elimination tree's subtrees on the evaluator's threads; bitwise the same result
  // for any number of threads).
  Eigen::VectorXd Solve(const Eigen::VectorXd& b);

 private:
  // The lower triangle's pattern in the factor's order. Column j of vertex v (its
  // DOFs d >= j first, then the vertices after v adjacent to it, in order) takes its
  // values from the blocks listed for v: entry_block_ (the structure's block (u, v)),
  // entry_vertex_ (u) and entry_row_ (the offset of u's first row below the diagonal
  // block).
  void BuildPattern(const SystemStructure& structure, const VertexDofs& dofs);

  // lx_ = the lower triangle of P^T G_k P = -P^T M P, columns in parallel.
  void AssembleValues(const VertexDofs& dofs, const SystemEvaluator& evaluator);

  cholmod_sparse Matrix() const {
    return SymmetricView(static_cast<int>(perm_.size()), lp_.data(), li_.data(), lx_.data(), StoredTriangle::kLower);
  }

  CholeskyOrdering ordering_;
  SupernodalCholesky cholesky_;
  std::vector<int> dims_;
  std::vector<int> order_, first_dof_, perm_;  // vertices in pivot order; DOF k's index in dofs
  std::vector<int> entry_start_, entry_block_, entry_vertex_, entry_row_;
  std::vector<int> lp_, li_;
  std::vector<double> lx_, permuted_;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_METRIC_CHOLESKY_H_
