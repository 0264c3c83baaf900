#include "solvers/newton_system.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>
#include <utility>

#include "shellspace/types.h"

#include "core/parallel.h"
#include "linalg/cholmod_views.h"
#include "linalg/supernodal_cholesky.h"

namespace shellspace {
namespace internal {
// A Cholesky factorization of A + shift I, the shift (0 if possible) chosen for A to
// be positive definite: it starts from a tenth of the previous call's and grows
// tenfold from 1e-7 of the largest diagonal entry until the factorization succeeds.
// A is given by its upper triangle.
class ShiftedCholesky {
 public:
  ShiftedCholesky(CholeskyOrdering ordering, int num_threads) : llt_(Options(ordering, num_threads)) {}

  // The symbolic analysis, once: every matrix passed later has a's pattern.
  void Analyze(const Eigen::SparseMatrix<double>& a) {
    if (llt_.analyzed()) return;
    if (!llt_.Analyze(SymmetricView(a, StoredTriangle::kUpper)))
      throw Error("Newton: the symbolic analysis of the Hessian failed (out of memory?)");
  }
  bool analyzed() const { return llt_.analyzed(); }
  // The analysis of `other` (analysed, not yet factorized) instead, for matrices of its
  // pattern: the same ordering, without computing it again.
  void CopyAnalysis(const ShiftedCholesky& other) {
    if (!llt_.CopyAnalysis(other.llt_))
      throw Error("Newton: copying the symbolic analysis of the Hessian failed (out of memory?)");
  }
  // A is the diagonal block [begin, begin + size) of `h`'s upper triangle, factorized
  // from h itself (SupernodalCholesky::FactorizeBlock).
  double Factorize(const Eigen::SparseMatrix<double>& h, int begin, int size) {
    double max_diagonal = 0.0;
    for (int i = begin; i < begin + size; ++i) max_diagonal = std::max(max_diagonal, std::abs(h.coeff(i, i)));
    const double min_shift = 1e-7 * max_diagonal;
    shift_ = shift_ >= 10 * min_shift ? shift_ / 10 : 0.0;
    for (int attempt = 0;; ++attempt) {
      if (llt_.FactorizeBlock(h, begin, size, shift_)) return shift_;
      if (attempt > 40) throw Error("Newton: cannot factorize the Hessian even with a large shift");
      shift_ = std::max(10 * shift_, min_shift);
    }
  }
  // Forgets the shift of earlier calls (the analysis stays).
  void ResetShift() { shift_ = 0.0; }
  // Frees the factor's values until the next factorization (the analysis stays).
  void ReleaseFactor() { llt_.ReleaseFactorValues(); }
  // Factorizes A itself; false if it is not positive definite.
  bool TryFactorize(const Eigen::SparseMatrix<double>& h, int begin, int size) {
    return llt_.FactorizeBlock(h, begin, size);
  }
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) const {
    Eigen::VectorXd x = b;
    llt_.Forward(x.data());
    llt_.Backward(x.data());
    return x;
  }
  // X <- A^{-1} X for the columns of X, in one pass over the factor.
  void SolveColumns(Eigen::MatrixXd* x) const { llt_.SolveColumns(x->data(), static_cast<int>(x->cols())); }
  void Forward(double* v) const { llt_.Forward(v); }
  void Backward(double* v) const { llt_.Backward(v); }
  // The symbolic analysis' counts: flops of a factorization, non-zeros of the factor.
  double flops() const { return llt_.flops(); }
  double factor_nonzeros() const { return llt_.factor_nonzeros(); }

 private:
  static SupernodalCholeskyOptions Options(CholeskyOrdering ordering, int num_threads) {
    SupernodalCholeskyOptions options;
    options.ordering = ordering;
    options.num_threads = num_threads;
    return options;
  }
  SupernodalCholesky llt_;
  double shift_ = 0.0;
};

namespace {

// The diagonal blocks' first unknowns, the last entry the number of unknowns.
std::vector<int> BlockOffsets(const PathNewtonProblem& problem) {
  std::vector<int> offsets;
  for (int b = 0; b <= problem.num_blocks(); ++b) offsets.push_back(problem.block_offset(b));
  return offsets;
}

// The blocks this process factorizes and solves: all of them, or with segment groups
// its own.
std::vector<int> OwnBlocks(const PathNewtonProblem& problem) {
  std::vector<int> blocks;
  for (int b = 0; b < problem.num_blocks(); ++b)
    if (!problem.segment_groups() || problem.segment_groups()->Owns(b)) blocks.push_back(b);
  return blocks;
}

// True if the diagonal blocks [a, a + size) and [b, b + size) of the column-major `m`
// store the same pattern (the row indices of each column, relative to the block),
// that is, if m.block(a, a, size, size) and m.block(b, b, size, size) have the same
// outer and inner index arrays. Reads the two blocks' columns once, copying nothing.
bool SameBlockPattern(const Eigen::SparseMatrix<double>& m, int a, int b, int size) {
  using Entry = Eigen::SparseMatrix<double>::InnerIterator;
  for (int j = 0; j < size; ++j) {
    Entry p(m, a + j), q(m, b + j);
    while (p && p.row() < a) ++p;
    while (q && q.row() < b) ++q;
    for (;; ++p, ++q) {
      const bool in_a = p && p.row() < a + size, in_b = q && q.row() < b + size;
      if (in_a != in_b) return false;
      if (!in_a) break;
      if (p.row() - a != q.row() - b) return false;
    }
  }
  return true;
}

}  // namespace

// (K = 2: one block; kBlockPcg then differs from kCholesky only where H is indefinite:
// CG on H preconditioned by the Gauss-Newton factorization instead of a Gauss-Newton step.)
NewtonSystem::NewtonSystem(const PathNewtonProblem& problem, NewtonLinearSolver solver, CholeskyOrdering ordering)
    : problem_(problem),
      solver_(solver),
      ordering_(ordering),
      full_(std::make_unique<ShiftedCholesky>(ordering, problem.num_threads())),
      pcg_(BlockOffsets(problem), problem.num_threads()) {
  if (const SegmentGroups* groups = problem.segment_groups())
    pcg_.SetSolvedBlocks(OwnBlocks(problem), [groups](double* z) { groups->ShareBlocks(z); });
}

NewtonSystem::~NewtonSystem() = default;

bool NewtonSystem::Factorize(const Eigen::SparseMatrix<double>& hessian, bool allow_shift, double* shift) {
  *shift = 0.0;
  have_factors_ = false;
  if (solver_ == NewtonLinearSolver::kCholesky) {
    full_->Analyze(hessian);
    const int n = static_cast<int>(hessian.rows());
    if (!allow_shift) return full_->TryFactorize(hessian, 0, n);
    *shift = full_->Factorize(hessian, 0, n);
    return true;
  }
  // The blocks are factorized concurrently on the problem's threads (BLAS then runs
  // single-threaded, SerialBlas); with segment groups each process factorizes its own.
  const SegmentGroups* groups = problem_.segment_groups();
  const int num_blocks = problem_.num_blocks();
  while (static_cast<int>(blocks_.size()) < num_blocks) blocks_.push_back(std::make_unique<ShiftedCholesky>(ordering_, problem_.num_threads()));
  const std::vector<int> mine = OwnBlocks(problem_);
  std::vector<double> shifts(mine.size(), 0.0);
  std::vector<std::exception_ptr> errors(mine.size());
  // (An analysis that failed is reported as the first block's failure, so that the
  // processes agree on it below as on any other.)
  if (!mine.empty()) errors[0] = AnalyzeBlocks(hessian, mine);
  std::atomic<bool> definite(errors.empty() || !errors[0]);
  // A refactorization overwrites every factor, each thread's first block while the
  // other threads factorize theirs. The blocks a thread takes later give their old
  // values up now and allocate new ones when their turn comes: at most the factors of
  // the blocks started are allocated beside the threads' workspaces, as at the first
  // factorization, not all of them (the same factors, ForEachOnThreads' round-robin).
  const int threads = std::min<int>(problem_.num_threads(), static_cast<int>(mine.size()));
  for (std::size_t i = std::max(threads, 0); i < mine.size(); ++i) blocks_[mine[i]]->ReleaseFactor();
  ForEachOnThreads(problem_.num_threads(), static_cast<int>(mine.size()), [&](int i) {
    if (!definite) return;
    const int b = mine[i];
    try {
      const int begin = problem_.block_offset(b), size = problem_.block_offset(b + 1) - begin;
      if (!allow_shift) {
        if (!blocks_[b]->TryFactorize(hessian, begin, size)) definite = false;
      } else {
        shifts[i] = blocks_[b]->Factorize(hessian, begin, size);
      }
    } catch (...) {
      errors[i] = std::current_exception();
      definite = false;
    }
  });
  const bool failed = std::any_of(errors.begin(), errors.end(), [](const std::exception_ptr& e) { return bool(e); });
  // Every process takes the same branch: a failure or indefinite block anywhere is everyone's.
  const bool failed_anywhere = groups ? !groups->processes().AllOf(!failed) : failed;
  for (const std::exception_ptr& error : errors)
    if (error) std::rethrow_exception(error);
  if (failed_anywhere) throw Error("Newton: a block factorization failed in another process");
  if (groups ? !groups->processes().AllOf(definite) : !definite) return false;
  if (groups) {
    shifts = groups->GatherBlockValues(shifts);
    std::vector<double> flops, nonzeros;
    for (int b : mine) flops.push_back(blocks_[b]->flops()), nonzeros.push_back(blocks_[b]->factor_nonzeros());
    block_flops_ = groups->GatherBlockValues(flops);
    block_factor_nonzeros_ = groups->GatherBlockValues(nonzeros);
  }
  for (double s : shifts) *shift = std::max(*shift, s);
  have_factors_ = true;
  return true;
}

std::exception_ptr NewtonSystem::AnalyzeBlocks(const Eigen::SparseMatrix<double>& hessian,
                                               const std::vector<int>& mine) {
  // The blocks to analyse, one per distinct pattern, and the others with the block
  // whose analysis they copy.
  std::vector<int> analysed;
  std::vector<std::pair<int, int>> copies;
  for (int b : mine) {
    if (blocks_[b]->analyzed()) continue;
    const int begin = problem_.block_offset(b), size = problem_.block_offset(b + 1) - begin;
    int source = -1;
    for (int a : analysed) {
      if (problem_.block_offset(a + 1) - problem_.block_offset(a) == size &&
          SameBlockPattern(hessian, problem_.block_offset(a), begin, size)) {
        source = a;
        break;
      }
    }
    if (source < 0)
      analysed.push_back(b);
    else
      copies.emplace_back(b, source);
  }
  std::vector<std::exception_ptr> errors(analysed.size());
  ForEachOnThreads(problem_.num_threads(), static_cast<int>(analysed.size()), [&](int i) {
    const int b = analysed[i];
    try {
      const int begin = problem_.block_offset(b), size = problem_.block_offset(b + 1) - begin;
      const Eigen::SparseMatrix<double> block = hessian.block(begin, begin, size, size);
      blocks_[b]->Analyze(block);
    } catch (...) {
      errors[i] = std::current_exception();
    }
  });
  symbolic_analyses_ += static_cast<int>(analysed.size());
  for (const std::exception_ptr& error : errors)
    if (error) return error;
  // (Before any factorization: a copy reads the analysed factor, which the
  // factorization then turns numeric.)
  try {
    for (const auto& [b, source] : copies) blocks_[b]->CopyAnalysis(*blocks_[source]);
  } catch (...) {
    return std::current_exception();
  }
  return nullptr;
}

void NewtonSystem::Reset() {
  have_factors_ = false;
  full_->ResetShift();
  for (auto& block : blocks_) block->ResetShift();
}

double NewtonSystem::FactorizationWork() const {
  double flops = 0.0;
  if (problem_.segment_groups()) {
    for (double f : block_flops_) flops += f;
  } else {
    for (const auto& block : blocks_) flops += block->flops();
  }
  return flops;
}

double NewtonSystem::CgIterationWork(const Eigen::SparseMatrix<double>& hessian) const {
  double flops = 4.0 * static_cast<double>(hessian.nonZeros());
  if (problem_.segment_groups()) {
    for (double n : block_factor_nonzeros_) flops += 4.0 * n;
  } else {
    for (const auto& block : blocks_) flops += 4.0 * block->factor_nonzeros();
  }
  return kCgFlopWeight * flops;
}

Eigen::VectorXd NewtonSystem::Solve(const Eigen::SparseMatrix<double>& hessian, const Eigen::VectorXd& gradient,
                                    double forcing, int max_iterations, CgResult* result) const {
  *result = CgResult();
  if (solver_ == NewtonLinearSolver::kCholesky) return full_->Solve(-gradient);
  return pcg_.Solve(hessian, -gradient, forcing, max_iterations, BlockForward(), BlockBackward(), result);
}

Eigen::MatrixXd NewtonSystem::SolveColumns(Eigen::MatrixXd b) const {
  if (solver_ != NewtonLinearSolver::kCholesky) throw Error("NewtonSystem::SolveColumns needs kCholesky");
  full_->SolveColumns(&b);
  return b;
}

Eigen::VectorXd NewtonSystem::SolveWithBlockFactors(const Eigen::VectorXd& b) const {
  if (solver_ != NewtonLinearSolver::kBlockPcg || !have_factors_)
    throw Error("NewtonSystem::SolveWithBlockFactors needs kBlockPcg and its factors");
  return pcg_.Precondition(b, BlockForward(), BlockBackward());
}

BlockPcg::HalfSolve NewtonSystem::BlockForward() const {
  return [this](int block, double* v) { blocks_[block]->Forward(v); };
}

BlockPcg::HalfSolve NewtonSystem::BlockBackward() const {
  return [this](int block, double* v) { blocks_[block]->Backward(v); };
}

}  // namespace internal
}  // namespace shellspace
