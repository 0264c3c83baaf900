// Internal: conjugate gradients on a symmetric matrix given by its upper triangle,
// preconditioned by the factors of its diagonal blocks (block Jacobi), on threads.
//
// The preconditioner is M = diag(A_1, .., A_B) with each A_b = P^T L L^T P given by two
// halves of its solve, Forward v <- L^{-1} P v and Backward v <- P^T L^{-T} v, so a
// block may be solved by two threads one after the other. CG starts from zero, stops
// at the relative residual |r| <= forcing |b|, and is truncated at the first direction
// of non-positive curvature (the iterate so far is returned; at the first direction the
// preconditioned steepest-descent step M^{-1} b, a descent direction for minimizing
// 1/2 x^T A x - b^T x). One iteration costs one product with A (4 nnz flops) and one
// preconditioner solve (4 nnz(L) flops).
#ifndef SHELLSPACE_SRC_LINALG_BLOCK_PCG_H_
#define SHELLSPACE_SRC_LINALG_BLOCK_PCG_H_

#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

namespace shellspace {
namespace internal {

// How a CG solve ended.
struct CgResult {
  int iterations = 0;
  bool reached = true;              // the forcing residual was reached
  bool negative_curvature = false;  // truncated at a direction of non-positive curvature
};

// Preconditioned conjugate gradients from zero on an operator given by its product:
// multiply(p) = A p, precondition(r) = M^{-1} r, both symmetric, M positive definite.
// Stops at |r| <= forcing |b|, after max_iterations, or at the first direction of
// non-positive curvature (truncated as described above: the iterate so far, at the
// first direction M^{-1} b). BlockPcg::Solve is this with a matrix and block factors;
// a matrix-free operator (a reduced Hessian's product) uses it directly.
Eigen::VectorXd PreconditionedCg(const Eigen::VectorXd& b, double forcing, int max_iterations,
                                 const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& multiply,
                                 const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& precondition,
                                 CgResult* result);

class BlockPcg {
 public:
  // v <- one half of block b's solve, v pointing at the block's first unknown.
  using HalfSolve = std::function<void(int block, double* v)>;

  // Block b holds the unknowns [offsets[b], offsets[b + 1]).
  BlockPcg(std::vector<int> offsets, int num_threads);

  int num_blocks() const { return static_cast<int>(offsets_.size()) - 1; }

  // x with A x ~ b as above; `result` says how CG ended.
  Eigen::VectorXd Solve(const Eigen::SparseMatrix<double>& upper, const Eigen::VectorXd& b, double forcing,
                        int max_iterations, const HalfSolve& forward, const HalfSolve& backward,
                        CgResult* result) const;

  // A p, A given by its upper triangle: each thread takes a run of columns of about
  // equal non-zeros and accumulates into its own vector (the upper triangle's entries
  // scatter into other threads' rows); the vectors are summed at the end. The result
  // lives until the next call.
  const Eigen::VectorXd& Multiply(const Eigen::SparseMatrix<double>& upper, const Eigen::VectorXd& p) const;

  // Only `blocks` (ascending) are solved by this process' Precondition; `share(z)` then
  // fills in the others' entries of z (from the processes that solved them). Default:
  // every block solved here.
  void SetSolvedBlocks(std::vector<int> blocks, std::function<void(double* z)> share);

  // M^{-1} r.
  Eigen::VectorXd Precondition(const Eigen::VectorXd& r, const HalfSolve& forward, const HalfSolve& backward) const;

 private:
  std::vector<int> offsets_;
  int num_threads_;
  std::vector<int> solved_;  // the blocks Precondition solves
  std::function<void(double*)> share_;
  mutable std::vector<Eigen::VectorXd> products_;  // Multiply's per-thread sums
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_LINALG_BLOCK_PCG_H_
