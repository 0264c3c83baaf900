// Internal: the sparse Cholesky factorization A + shift I = P^T L L^T P of a symmetric
// positive definite matrix by CHOLMOD's supernodal LL^T, its symbolic analysis and
// solve workspaces kept across numeric factorizations.
//
// Usage:
//   SupernodalCholesky cholesky({CholeskyOrdering::kMetis});
//   const cholmod_sparse a = SymmetricView(matrix, StoredTriangle::kUpper);
//   if (!cholesky.analyzed()) cholesky.Analyze(a);      // once per pattern
//   other.CopyAnalysis(cholesky);                       // another matrix of a's pattern
//   if (!cholesky.Factorize(a)) { ... not positive definite ... }
//   cholesky.Solve(b, x);                               // x = A^{-1} b
//   cholesky.Forward(v); cholesky.Backward(v);          // the same, in halves
//   cholesky.SolveOnThreads(b, x);                      // SupernodalSolver's threads
//
// Conventions: A is given as a view (linalg/cholmod_views.h) of one stored triangle;
// every matrix factorized has the pattern of the analyzed one (values may change, the
// permutation P and the supernodes stay). Vectors are n doubles in A's order.
// Analyze and Factorize run under CholmodContext::Serial(num_threads) (CHOLMOD's
// OpenMP serialized; OpenBLAS on one thread when num_threads > 1).
//
// Cost: the analysis orders the pattern (options.ordering; linalg/fill_ordering.h) and
// counts the factor (flops(), factor_nonzeros()); a factorization costs flops() in
// dense BLAS 3 kernels; a solve reads the factor twice (memory bound). Not thread
// safe: one call at a time.
#ifndef SHELLSPACE_SRC_LINALG_SUPERNODAL_CHOLESKY_H_
#define SHELLSPACE_SRC_LINALG_SUPERNODAL_CHOLESKY_H_

#include <memory>

#include <Eigen/SparseCore>
#include <cholmod.h>

#include "linalg/cholmod_context.h"
#include "linalg/cholmod_views.h"
#include "linalg/fill_ordering.h"
#include "linalg/supernodal_solve.h"

namespace shellspace {
namespace internal {

struct SupernodalCholeskyOptions {
  // The fill-reducing ordering cholmod_analyze applies; kNatural for a matrix already
  // in its pivot order.
  CholeskyOrdering ordering = CholeskyOrdering::kCholmodDefault;
  // cholmod_analyze postorders the elimination tree (and permutes the matrix on every
  // factorization accordingly); false for a matrix already postordered.
  bool postorder = true;
  // Allocate the numeric factor at the analysis and ask for transparent huge pages
  // for it (Linux): for large factors, a page fault per 2 MB instead of per 4 kB.
  bool advise_huge_pages = false;
  // The caller's solver threads: SolveOnThreads' threads and the BLAS guard.
  int num_threads = 1;
  // Set SolveOnThreads' solver up at the first successful factorization of an
  // analysis (false: at the first SolveOnThreads).
  bool prepare_threaded_solve = false;
};

class SupernodalCholesky {
 public:
  explicit SupernodalCholesky(const SupernodalCholeskyOptions& options = {});
  ~SupernodalCholesky();
  SupernodalCholesky(const SupernodalCholesky&) = delete;
  SupernodalCholesky& operator=(const SupernodalCholesky&) = delete;

  // The symbolic analysis of a's pattern, replacing an earlier one. False if CHOLMOD
  // fails; throws Error if the numeric factor would not fit in memory (memory_budget.h).
  bool Analyze(const cholmod_sparse& a);
  bool analyzed() const { return factor_ != nullptr; }
  // The analysis of `other` (analyzed, not yet factorized, without advise_huge_pages),
  // replacing an earlier one, for matrices of the pattern `other` analyzed: a copy of
  // its symbolic factor, so the same permutation and supernodes as Analyze of that
  // pattern gives (the factorizations and solves are the same bit for bit) at the cost
  // of copying the symbolic factor instead of ordering. The options that shape an
  // analysis (ordering, postorder) must be other's. False if CHOLMOD fails; throws
  // Error as Analyze.
  bool CopyAnalysis(const SupernodalCholesky& other);

  // The numeric factorization of a + shift I (a with the analyzed pattern). False if
  // that is not positive definite (or CHOLMOD fails); the factor is then unusable
  // until a factorization succeeds.
  bool Factorize(const cholmod_sparse& a, double shift = 0.0);
  // Factorize of the diagonal block [begin, begin + size) of `upper` (its upper
  // triangle read, as a kUpper view's; the block with the analyzed pattern), from `upper` itself:
  // the permuted lower triangle tril(P A P^T) that CHOLMOD factorizes is gathered into
  // a workspace and factorized in the factor's order as it stands, instead of a copy of
  // the block and CHOLMOD's own permuted copy of that copy (half the memory beside the
  // factor). The same factor as Factorize of the block, bit for bit.
  bool FactorizeBlock(const Eigen::SparseMatrix<double>& upper, int begin, int size, double shift = 0.0);

  // Frees the numeric factor (the analysis stays): the next factorization allocates it
  // anew. Until then the factor is unusable.
  void ReleaseFactorValues();

  // x = A^{-1} b by cholmod_solve2 into the kept workspaces. x may be b. NaN if
  // CHOLMOD fails (out of memory).
  void Solve(const double* b, double* x) const;
  // X = A^{-1} X in place for the n x num_columns column-major X: one pass over the
  // factor for all columns (BLAS 3 kernels), much cheaper than a solve per column.
  // NaN if CHOLMOD fails.
  void SolveColumns(double* x, int num_columns) const;
  // v <- L^{-1} P v, and v <- P^T L^{-T} v: Backward(Forward(v)) is Solve's result,
  // whichever thread runs each half.
  void Forward(double* v) const;
  void Backward(double* v) const;
  // x = A^{-1} b by SupernodalSolver (linalg/supernodal_solve.h) on num_threads
  // threads: bitwise the same for any thread count; agrees with Solve to rounding.
  // x may be b.
  void SolveOnThreads(const double* b, double* x);

  int size() const { return factor_ != nullptr ? static_cast<int>(factor_->n) : 0; }
  // The analysis' counts: flops of one factorization, non-zeros of L.
  double flops() const { return flops_; }
  double factor_nonzeros() const { return factor_nonzeros_; }
  const cholmod_factor* factor() const { return factor_; }
  CholmodContext* context() { return &context_; }

 private:
  // cholmod_factorize_p of s + shift I into factor_, the threaded solve prepared.
  bool FactorizeView(const cholmod_sparse& s, double shift);
  // Frees the analysis and what was built on it.
  void Release();
  // After factor_ holds a new analysis: the memory check, the huge pages.
  bool FinishAnalysis();
  // out <- the `system` (CHOLMOD_P, CHOLMOD_L, ...) solve of v, then copied into v.
  void Apply(int system, double* v, cholmod_dense** out) const;

  SupernodalCholeskyOptions options_;
  mutable CholmodContext context_;
  cholmod_factor* factor_ = nullptr;
  double flops_ = 0.0, factor_nonzeros_ = 0.0;  // the analysis' counts
  std::unique_ptr<SupernodalSolver> solver_;  // for factor_'s analysis
  // cholmod_solve2's workspaces: results of the triangular and the permutation
  // systems, and its internal Y and E.
  mutable cholmod_dense *x_ = nullptr, *p_ = nullptr, *y_ = nullptr, *e_ = nullptr;
  // SolveColumns' (kept apart: their shapes differ from the single column's).
  mutable cholmod_dense *columns_x_ = nullptr, *columns_y_ = nullptr, *columns_e_ = nullptr;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_LINALG_SUPERNODAL_CHOLESKY_H_
