// Internal: the linear solves of the path energy's Newton method, H d = -g with H the
// reduced Hessian's upper triangle (path_newton.h).
//
// kCholesky factorizes H (linalg/supernodal_cholesky.h, symbolic analysis once), shifted where
// it is not positive definite. kBlockPcg factorizes the diagonal blocks (one per inner
// shape, concurrently) and runs conjugate gradients on H preconditioned by them
// (linalg/block_pcg.h); the factors may be kept for later iterations, and the work
// model below (in factorization flops, not timings, so that runs are reproducible)
// decides when. With segment groups (segment_groups.h) each process factorizes and
// solves its own blocks and the solves are shared, so that every process runs the same
// CG.
#ifndef SHELLSPACE_SRC_SOLVERS_NEWTON_SYSTEM_H_
#define SHELLSPACE_SRC_SOLVERS_NEWTON_SYSTEM_H_

#include <exception>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "shellspace/interpolation.h"
#include "linalg/block_pcg.h"
#include "linalg/fill_ordering.h"
#include "solvers/path_newton.h"

namespace shellspace {
namespace internal {

class ShiftedCholesky;

// The relative price of the linear algebra's flops: factorizations run at several
// GFlop/s (supernodal, BLAS 3), triangular solves and the sparse Hessian product are
// memory bound, so a CG flop is worth about 2 factorization flops.
constexpr double kCgFlopWeight = 2.0;
// Factors are reused only where a factorization costs at least this many CG
// iterations, as modelled; where it costs fewer, reuse saves nothing and only perturbs
// the hard cases' trajectories.
constexpr double kMinReuseRatio = 8.0;

class NewtonSystem {
 public:
  NewtonSystem(const PathNewtonProblem& problem, NewtonLinearSolver solver, CholeskyOrdering ordering);
  ~NewtonSystem();
  NewtonSystem(const NewtonSystem&) = delete;
  NewtonSystem& operator=(const NewtonSystem&) = delete;

  // With `allow_shift` false: factorizes H (or its diagonal blocks) as it is and
  // returns false if that is not positive definite. With `allow_shift`: shifts as
  // needed; returns true. `shift` is the largest shift used.
  bool Factorize(const Eigen::SparseMatrix<double>& hessian, bool allow_shift, double* shift);

  // kBlockPcg: the symbolic analyses run so far by this process. Blocks of one pattern
  // (compared as stored: the inner shapes of a path usually have the same) share one
  // analysis, copied to the others before their first factorization: the orderings,
  // factors and solves are bitwise those of an analysis per block.
  int symbolic_analyses() const { return symbolic_analyses_; }

  // A new solve on the same problem: the symbolic analyses stay, factors and shifts
  // are forgotten.
  void Reset();
  const PathNewtonProblem& problem() const { return problem_; }
  NewtonLinearSolver solver() const { return solver_; }
  CholeskyOrdering ordering() const { return ordering_; }

  // kBlockPcg: block factors (positive definite, of H or of the Gauss-Newton matrix at
  // an earlier iterate) are in place and can precondition CG on a later H.
  bool block_preconditioned() const { return solver_ == NewtonLinearSolver::kBlockPcg; }
  bool has_factors() const { return have_factors_; }

  // kBlockPcg, in factorization flops: one factorization of the blocks, and one CG
  // iteration on `hessian` (the triangular solves and the product with H).
  double FactorizationWork() const;
  double CgIterationWork(const Eigen::SparseMatrix<double>& hessian) const;

  // kCholesky: the Newton step. kBlockPcg: CG from zero to a relative residual
  // `forcing`, truncated at negative curvature and after `max_iterations`.
  Eigen::VectorXd Solve(const Eigen::SparseMatrix<double>& hessian, const Eigen::VectorXd& gradient, double forcing,
                        int max_iterations, CgResult* result) const;

  // kCholesky: H^{-1} B for the columns of B (the last factorization's, shifted as it
  // was), in one pass over the factor.
  Eigen::MatrixXd SolveColumns(Eigen::MatrixXd b) const;

  // kBlockPcg with factors: M^{-1} b, M the block diagonal of the factorized H (H^{-1} b
  // itself where H is block diagonal).
  Eigen::VectorXd SolveWithBlockFactors(const Eigen::VectorXd& b) const;

 private:
  // The symbolic analyses of the blocks in `mine` not yet analysed: one per distinct
  // pattern, concurrently, then the copies. The first error, or null.
  std::exception_ptr AnalyzeBlocks(const Eigen::SparseMatrix<double>& hessian, const std::vector<int>& mine);
  // The halves of the block factors' solves, as BlockPcg takes them.
  BlockPcg::HalfSolve BlockForward() const;
  BlockPcg::HalfSolve BlockBackward() const;

  const PathNewtonProblem& problem_;
  NewtonLinearSolver solver_;
  CholeskyOrdering ordering_;
  std::unique_ptr<ShiftedCholesky> full_;
  std::vector<std::unique_ptr<ShiftedCholesky>> blocks_;
  BlockPcg pcg_;
  bool have_factors_ = false;
  int symbolic_analyses_ = 0;
  // With segment groups: every block's analysis counts, from the process that owns it.
  std::vector<double> block_flops_, block_factor_nonzeros_;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_NEWTON_SYSTEM_H_
