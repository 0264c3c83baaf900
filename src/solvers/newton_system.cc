#include "solvers/newton_system.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <exception>
#include <limits>

#include <Eigen/CholmodSupport>

#include "core/parallel.h"
#include "linalg/serial_threads.h"

namespace shellspace {
namespace internal {
namespace {

// Eigen's supernodal LLT, with its solves through CHOLMOD's cholmod_solve2 into kept
// workspaces (Eigen's solve allocates the result and CHOLMOD's workspaces on every
// call) and in halves: Forward y = L^{-1} P b and Backward x = P^T L^{-T} y, A + shift
// I = P^T L L^T P. A whole solve is Backward(Forward(b)), the same operations whichever
// thread runs each half.
class Cholesky : public Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Upper> {
 public:
  Cholesky() = default;
  Cholesky(const Cholesky&) = delete;
  Cholesky& operator=(const Cholesky&) = delete;
  ~Cholesky() {
    for (cholmod_dense** w : {&x_, &y_, &e_, &p_}) cholmod_free_dense(w, &cholmod());
  }
  // v <- L^{-1} P v.
  void Forward(double* v) const {
    Apply(CHOLMOD_P, v);
    Apply(CHOLMOD_L, v);
  }
  // v <- P^T L^{-T} v.
  void Backward(double* v) const {
    Apply(CHOLMOD_Lt, v);
    Apply(CHOLMOD_Pt, v);
  }

 private:
  void Apply(int system, double* v) const {
    const std::size_t n = m_cholmodFactor->n;
    cholmod_dense b{};
    b.nrow = b.d = b.nzmax = n;
    b.ncol = 1;
    b.x = v;
    b.xtype = CHOLMOD_REAL;
    b.dtype = CHOLMOD_DOUBLE;
    cholmod_dense** out = system == CHOLMOD_P || system == CHOLMOD_Pt ? &p_ : &x_;
    // (It fails only without memory for its workspaces; NaN then ends the solve as a
    // non-finite step.)
    cholmod_common* common = &const_cast<Cholesky*>(this)->cholmod();
    if (!cholmod_solve2(system, m_cholmodFactor, &b, nullptr, out, nullptr, &y_, &e_, common))
      std::fill_n(v, n, std::numeric_limits<double>::quiet_NaN());
    else
      std::copy_n(static_cast<const double*>((*out)->x), n, v);
  }
  mutable cholmod_dense *x_ = nullptr, *y_ = nullptr, *e_ = nullptr, *p_ = nullptr;
};

}  // namespace

// A Cholesky factorization of A + shift I, the shift (0 if possible) chosen for A to
// be positive definite: it starts from a tenth of the previous call's and grows
// tenfold from 1e-7 of the largest diagonal entry until the factorization succeeds.
class ShiftedCholesky {
 public:
  // The symbolic analysis, once: every matrix passed later has a's pattern.
  void Analyze(const Eigen::SparseMatrix<double>& a, int ordering) {
    if (analyzed_) return;
    analyzed_ = true;
    llt_.cholmod().print = 0;  // indefinite matrices are expected and handled here
    if (ordering >= 0) {
      llt_.cholmod().nmethods = 1;
      llt_.cholmod().method[0].ordering = ordering;
    }
    internal::SerialOpenMp serial_openmp;
    llt_.analyzePattern(a);
  }
  double Factorize(const Eigen::SparseMatrix<double>& a) {
    double max_diagonal = 0.0;
    for (int i = 0; i < a.outerSize(); ++i) max_diagonal = std::max(max_diagonal, std::abs(a.coeff(i, i)));
    const double min_shift = 1e-7 * max_diagonal;
    shift_ = shift_ >= 10 * min_shift ? shift_ / 10 : 0.0;
    internal::SerialOpenMp serial_openmp;
    for (int attempt = 0;; ++attempt) {
      llt_.setShift(shift_);
      llt_.factorize(a);
      if (llt_.info() == Eigen::Success) return shift_;
      if (attempt > 40) throw Error("Newton: cannot factorize the Hessian even with a large shift");
      shift_ = std::max(10 * shift_, min_shift);
    }
  }
  // Forgets the shift of earlier calls (the analysis stays).
  void ResetShift() { shift_ = 0.0; }
  // Factorizes A itself; false if it is not positive definite.
  bool TryFactorize(const Eigen::SparseMatrix<double>& a) {
    llt_.setShift(0.0);
    internal::SerialOpenMp serial_openmp;
    llt_.factorize(a);
    return llt_.info() == Eigen::Success;
  }
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) const {
    Eigen::VectorXd x = b;
    llt_.Forward(x.data());
    llt_.Backward(x.data());
    return x;
  }
  void Forward(double* v) const { llt_.Forward(v); }
  void Backward(double* v) const { llt_.Backward(v); }
  // The symbolic analysis' counts: flops of a factorization, non-zeros of the factor.
  double flops() const { return llt_.cholmod().fl; }
  double factor_nonzeros() const { return llt_.cholmod().lnz; }

 private:
  mutable Cholesky llt_;
  bool analyzed_ = false;
  double shift_ = 0.0;
};

namespace {

// The diagonal blocks' first unknowns, the last entry the number of unknowns.
std::vector<int> BlockOffsets(const PathNewtonProblem& problem) {
  std::vector<int> offsets;
  for (int k = 1; k <= problem.num_steps(); ++k) offsets.push_back(problem.shape_offset(k));
  return offsets;
}

}  // namespace

// (K = 2: one block; kBlockPcg then differs from kCholesky only where H is indefinite:
// CG on H preconditioned by the Gauss-Newton factorization instead of a Gauss-Newton step.)
NewtonSystem::NewtonSystem(const PathNewtonProblem& problem, NewtonLinearSolver solver, int ordering)
    : problem_(problem),
      solver_(solver),
      ordering_(ordering),
      full_(std::make_unique<ShiftedCholesky>()),
      pcg_(BlockOffsets(problem), problem.num_threads()) {}

NewtonSystem::~NewtonSystem() = default;

bool NewtonSystem::Factorize(const Eigen::SparseMatrix<double>& hessian, bool allow_shift, double* shift) {
  *shift = 0.0;
  have_factors_ = false;
  if (solver_ == NewtonLinearSolver::kCholesky) {
    full_->Analyze(hessian, ordering_);
    if (!allow_shift) return full_->TryFactorize(hessian);
    *shift = full_->Factorize(hessian);
    return true;
  }
  // The blocks are factorized concurrently on the problem's threads (BLAS then runs
  // single-threaded, SerialBlas).
  const int num_blocks = problem_.num_steps() - 1;
  while (static_cast<int>(blocks_.size()) < num_blocks) blocks_.push_back(std::make_unique<ShiftedCholesky>());
  std::vector<double> shifts(num_blocks, 0.0);
  std::vector<std::exception_ptr> errors(num_blocks);
  std::atomic<bool> definite(true);
  ForEachOnThreads(problem_.num_threads(), num_blocks, [&](int b) {
    if (!definite) return;
    try {
      const int begin = problem_.shape_offset(b + 1), size = problem_.shape_offset(b + 2) - begin;
      const Eigen::SparseMatrix<double> block = hessian.block(begin, begin, size, size);
      blocks_[b]->Analyze(block, ordering_);
      if (!allow_shift) {
        if (!blocks_[b]->TryFactorize(block)) definite = false;
      } else {
        shifts[b] = blocks_[b]->Factorize(block);
      }
    } catch (...) {
      errors[b] = std::current_exception();
      definite = false;
    }
  });
  for (const std::exception_ptr& error : errors)
    if (error) std::rethrow_exception(error);
  if (!definite) return false;
  for (double s : shifts) *shift = std::max(*shift, s);
  have_factors_ = true;
  return true;
}

void NewtonSystem::Reset() {
  have_factors_ = false;
  full_->ResetShift();
  for (auto& block : blocks_) block->ResetShift();
}

double NewtonSystem::FactorizationWork() const {
  double flops = 0.0;
  for (const auto& block : blocks_) flops += block->flops();
  return flops;
}

double NewtonSystem::CgIterationWork(const Eigen::SparseMatrix<double>& hessian) const {
  double flops = 4.0 * static_cast<double>(hessian.nonZeros());
  for (const auto& block : blocks_) flops += 4.0 * block->factor_nonzeros();
  return kCgFlopWeight * flops;
}

Eigen::VectorXd NewtonSystem::Solve(const Eigen::SparseMatrix<double>& hessian, const Eigen::VectorXd& gradient,
                                    double forcing, int max_iterations, CgResult* result) const {
  *result = CgResult();
  if (solver_ == NewtonLinearSolver::kCholesky) return full_->Solve(-gradient);
  return pcg_.Solve(
      hessian, -gradient, forcing, max_iterations, [this](int b, double* v) { blocks_[b]->Forward(v); },
      [this](int b, double* v) { blocks_[b]->Backward(v); }, result);
}

}  // namespace internal
}  // namespace shellspace
