// Internal: the solve A x = b with a CHOLMOD supernodal Cholesky factor, on several threads.
//
// A = P^T L L^T P, with L a numeric supernodal LL^T factor (cholmod_factorize with
// supernodal = CHOLMOD_SUPERNODAL, final_asis = 1; real, double, int indices) and P its
// permutation (L->Perm: the k-th pivot is A's row Perm[k]; NULL or the identity for a
// natural ordering). Forward L y = P b, backward L^T z = y, x = P^T z, as
// cholmod_solve2(CHOLMOD_A) computes them. Factor layout (cholmod_core.h): supernode s
// has columns super[s] .. super[s+1]-1 (nscol), rows s[pi[s] .. pi[s+1]-1] (nsrow, its
// own columns first), values x[px[s] ..] column-major, nsrow x nscol.
//
// Parallel scheme. Supernode s's parent in the supernodal elimination tree holds its
// first row below the diagonal (a larger index). Work w(s): the entries of L it reads
// plus a few per row below (the indexed scatter and gather; supernodal_solve.cc). The
// constructor splits the tree into disjoint subtrees dealt to the threads (greedy,
// heaviest first) and a "top" part (the ancestors of the split points) done by the
// calling thread: starting from the roots' subtrees it splits the heaviest splittable
// one into its children until the threads' work is balanced within 10% or the top
// holds more than 15% of it, and keeps the split minimizing max(thread work) + top
// work. Forward: each thread eliminates its subtrees' supernodes in increasing order,
// updating its own rows in place and writing the updates of top rows to one slot per
// (supernode, row); the top part then applies those slots and eliminates the top
// supernodes, all in increasing supernode order. So every row receives the same
// updates in the same order as in the serial solve. Backward: the top part in
// decreasing order, then the subtrees in parallel (they read only their ancestors'
// values). One thread, or a tree that does not split usefully: everything is top (the
// serial path, the same code).
//
// Dense kernels (supernodal_solve.cc): a supernode's columns in blocks of four, read
// once, with element-wise vector arithmetic (AVX2 where the CPU has it, else SSE2; no
// fused multiply-add, so both give the same bits). The result is bitwise the same for
// any thread count and either instruction set, and agrees with cholmod_solve2 to
// rounding.
//
// Cost: one pass over the factor forward and one backward (memory bound), as
// cholmod_solve2; on two threads the subtrees run concurrently. Threads are started
// per Solve (twice), so small factors (well under a millisecond per solve) are better
// solved on one thread.
#ifndef SHELLSPACE_SRC_SUPERNODAL_SOLVE_H_
#define SHELLSPACE_SRC_SUPERNODAL_SOLVE_H_

#include <vector>

#include <cholmod.h>

namespace shellspace {
namespace internal {

// The split the constructor chose.
struct SupernodalSplit {
  int threads = 1;            // threads with subtree work (1: the serial path)
  int subtrees = 0;           // subtrees dealt to them
  double top_fraction = 1.0;  // fraction of the work sum w(s) in the top part
  double imbalance = 0.0;     // max thread work / mean thread work - 1, over the subtrees
};

class SupernodalSolver {
 public:
  // Symbolic setup only (the tree, the split, the workspaces). `factor` must outlive
  // the solver; its numeric values (and L->x) may change between solves, by a
  // refactorization with the same symbolic analysis. num_threads < 1 counts as 1.
  // Throws shellspace::Error unless `factor` is a supernodal LL^T factor, real,
  // double, with int indices.
  SupernodalSolver(const cholmod_factor* factor, int num_threads);
  SupernodalSolver(const SupernodalSolver&) = delete;
  SupernodalSolver& operator=(const SupernodalSolver&) = delete;

  // x = A^{-1} b (n values each). x may be b (b is read before x is written); other
  // overlaps are not allowed. Not reentrant: one Solve at a time per solver.
  void Solve(const double* b, double* x);

  const SupernodalSplit& split() const { return split_; }
  int size() const { return n_; }

 private:
  void ChooseSplit(int num_threads);
  // y1 <- L11^{-1} y1 and e <- L21 y1 for supernode s.
  void ForwardBlock(const double* lx, int s, double* y, double* e) const;
  // z1 <- L11^{-T} (z1 - L21^T z(rows below)), g a workspace for the gathered z.
  void BackwardBlock(const double* lx, int s, double* z, double* g) const;
  void ForwardSubtrees(const double* lx, int thread);
  void ForwardTop(const double* lx);
  void BackwardTop(const double* lx);
  void BackwardSubtrees(const double* lx, int thread);

  const cholmod_factor* factor_;
  // The dense kernels (supernodal_solve.cc): panel, nscol, nsrow, the supernode's
  // entries of y or z, the rows below.
  void (*forward_)(const double*, int, int, double*, double*);
  void (*backward_)(const double*, int, int, double*, const double*);
  int n_ = 0, nsuper_ = 0;
  const int *super_ = nullptr, *pi_ = nullptr, *px_ = nullptr, *rows_ = nullptr;
  std::vector<int> perm_;  // empty: the identity

  SupernodalSplit split_;
  std::vector<int> column_owner_;                  // the thread owning column k, -1 for top columns
  std::vector<std::vector<int>> thread_supernodes_;  // increasing
  std::vector<int> top_supernodes_;                // increasing
  // Forward updates of top rows from subtree supernodes, in increasing supernode order:
  // supernode s's slots start at deferred_offset_[s]; deferred_rows_[k] is slot k's row;
  // top_supernodes_[j] applies the slots before deferred_before_[j] first.
  std::vector<int> deferred_offset_, deferred_rows_, deferred_before_;

  // Workspaces: the permuted right-hand side and solution, the deferred updates, and
  // per thread a column of the rows below a supernode.
  std::vector<double> y_, deferred_;
  std::vector<std::vector<double>> scratch_;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SUPERNODAL_SOLVE_H_
