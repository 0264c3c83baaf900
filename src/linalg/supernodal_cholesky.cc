#include "linalg/supernodal_cholesky.h"

#include <string>
#include <utility>
#include <vector>

#include "linalg/memory_budget.h"
#include "shellspace/types.h"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <limits>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace shellspace {
namespace internal {
namespace {

// Asks the kernel to back [data, data + bytes) with transparent huge pages where it
// allows them (Linux: THP "madvise" mode). Only the 2 MB-aligned interior is advised;
// a no-op elsewhere.
void AdviseHugePages(void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  const std::uintptr_t begin = (reinterpret_cast<std::uintptr_t>(data) + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t end = (reinterpret_cast<std::uintptr_t>(data) + bytes) & ~(kHuge - 1);
  if (end > begin) madvise(reinterpret_cast<void*>(begin), end - begin, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace

SupernodalCholesky::SupernodalCholesky(const SupernodalCholeskyOptions& options) : options_(options) {
  context_->supernodal = CHOLMOD_SUPERNODAL;
  context_->final_asis = 1;  // the factor stays supernodal LL^T
  if (options_.ordering != CholeskyOrdering::kCholmodDefault) {
    context_->nmethods = 1;
    context_->method[0].ordering = CholmodOrdering(options_.ordering);
  }
  context_->postorder = options_.postorder ? 1 : 0;
}

SupernodalCholesky::~SupernodalCholesky() {
  for (cholmod_dense** w : {&x_, &p_, &y_, &e_, &columns_x_, &columns_y_, &columns_e_})
    cholmod_free_dense(w, context_.get());
  Release();
}

void SupernodalCholesky::Release() {
  solver_.reset();
  if (factor_ != nullptr) cholmod_free_factor(&factor_, context_.get());
  flops_ = factor_nonzeros_ = 0.0;
}

bool SupernodalCholesky::Analyze(const cholmod_sparse& a) {
  CholmodContext::Serial serial(options_.num_threads);
  Release();
  factor_ = cholmod_analyze(const_cast<cholmod_sparse*>(&a), context_.get());
  if (factor_ == nullptr) return false;
  flops_ = context_->fl;
  factor_nonzeros_ = context_->lnz;
  return FinishAnalysis();
}

bool SupernodalCholesky::CopyAnalysis(const SupernodalCholesky& other) {
  if (!other.analyzed() || other.factor_->xtype != CHOLMOD_PATTERN)
    throw Error("SupernodalCholesky::CopyAnalysis needs an analysis not yet factorized");
  Release();
  factor_ = cholmod_copy_factor(other.factor_, context_.get());
  if (factor_ == nullptr) return false;
  flops_ = other.flops_;
  factor_nonzeros_ = other.factor_nonzeros_;
  return FinishAnalysis();
}

bool SupernodalCholesky::FinishAnalysis() {
  // The numeric factor's values (a supernodal factor's dense blocks, xsize, or the
  // factor's non-zeros) and a row index per non-zero at most.
  const double values = factor_->is_super ? static_cast<double>(factor_->xsize) : factor_nonzeros_;
  const double bytes = values * sizeof(double) + factor_nonzeros_ * sizeof(int);
  try {
    CheckFitsInMemory(bytes, "a sparse Cholesky factor of " + std::to_string(factor_->n) + " unknowns (" +
                                 std::to_string(static_cast<long long>(factor_nonzeros_)) + " non-zeros)");
  } catch (...) {
    Release();
    throw;
  }
  if (options_.advise_huge_pages) {
    // The numeric factor allocated now (CHOLMOD leaves it uninitialized) and advised
    // before the factorization first writes it.
    if (!cholmod_change_factor(CHOLMOD_REAL, 1, 1, 1, 1, factor_, context_.get())) {
      Release();
      return false;
    }
    AdviseHugePages(factor_->x, factor_->xsize * sizeof(double));
  }
  return true;
}

bool SupernodalCholesky::Factorize(const cholmod_sparse& a, double shift) {
  CholmodContext::Serial serial(options_.num_threads);
  return FactorizeView(a, shift);
}

bool SupernodalCholesky::FactorizeView(const cholmod_sparse& s, double shift) {
  double beta[2] = {shift, 0.0};
  const bool ok =
      cholmod_factorize_p(const_cast<cholmod_sparse*>(&s), beta, nullptr, 0, factor_, context_.get()) != 0 &&
      context_->status == CHOLMOD_OK && factor_->minor == factor_->n;
  if (ok && options_.prepare_threaded_solve && solver_ == nullptr)
    solver_ = std::make_unique<SupernodalSolver>(factor_, options_.num_threads);
  return ok;
}

void SupernodalCholesky::ReleaseFactorValues() {
  if (factor_ == nullptr || factor_->xtype == CHOLMOD_PATTERN) return;
  solver_.reset();  // (it reads the values)
  if (!cholmod_change_factor(CHOLMOD_PATTERN, 1, 1, 1, 1, factor_, context_.get()))
    throw Error("SupernodalCholesky: cannot free the numeric factor");
}

bool SupernodalCholesky::FactorizeBlock(const Eigen::SparseMatrix<double>& upper, int begin, int size,
                                        double shift) {
  CholmodContext::Serial serial(options_.num_threads);
  if (!factor_->is_super || static_cast<int>(factor_->n) != size)
    throw Error("SupernodalCholesky::FactorizeBlock needs a supernodal analysis of the block");
  // Entry (r, c) of the block, r <= c, is entry (max, min) of P A P^T's lower triangle
  // at the permuted places inverse[r], inverse[c]. Counted, placed, then each column's
  // rows sorted: the matrix cholmod_ptranspose(A, Perm) would give, entry for entry.
  const int* perm = static_cast<const int*>(factor_->Perm);
  std::vector<int> inverse(size);
  for (int k = 0; k < size; ++k) inverse[perm[k]] = k;
  auto for_each_entry = [&](auto&& visit) {
    for (int c = 0; c < size; ++c)
      for (Eigen::SparseMatrix<double>::InnerIterator it(upper, begin + c); it; ++it) {
        const int r = static_cast<int>(it.row()) - begin;
        if (r < 0 || r > c) continue;  // the coupling to earlier unknowns; (as a kUpper view) the lower triangle
        const int pr = inverse[r], pc = inverse[c];
        visit(std::min(pr, pc), std::max(pr, pc), it.value());
      }
  };
  std::vector<int> start(size + 1, 0);
  for_each_entry([&](int column, int, double) { ++start[column + 1]; });
  for (int k = 0; k < size; ++k) start[k + 1] += start[k];
  // (Left uninitialized: every entry is written below.)
  const std::unique_ptr<int[]> rows(new int[start[size]]);
  const std::unique_ptr<double[]> values(new double[start[size]]);
  std::vector<int> next(start.begin(), start.end() - 1);
  for_each_entry([&](int column, int row, double value) {
    rows[next[column]] = row;
    values[next[column]++] = value;
  });
  for (int k = 0; k < size; ++k)  // insertion sort: columns are short
    for (int p = start[k] + 1; p < start[k + 1]; ++p)
      for (int q = p; q > start[k] && rows[q - 1] > rows[q]; --q) {
        std::swap(rows[q - 1], rows[q]);
        std::swap(values[q - 1], values[q]);
      }
  const cholmod_sparse s = SymmetricView(size, start.data(), rows.get(), values.get(), StoredTriangle::kLower);
  // In the factor's order already: CHOLMOD factorizes a lower triangle of the natural
  // ordering as it stands. The permutation stays for the solves.
  const int ordering = factor_->ordering;
  factor_->ordering = CHOLMOD_NATURAL;
  const bool ok = FactorizeView(s, shift);
  factor_->ordering = ordering;
  return ok;
}

void SupernodalCholesky::Apply(int system, double* v, cholmod_dense** out) const {
  const int n = size();
  cholmod_dense b = DenseView(v, n);
  if (!cholmod_solve2(system, factor_, &b, nullptr, out, nullptr, &y_, &e_, context_.get()))
    std::fill_n(v, n, std::numeric_limits<double>::quiet_NaN());
  else
    std::copy_n(static_cast<const double*>((*out)->x), n, v);
}

void SupernodalCholesky::Solve(const double* b, double* x) const {
  if (x != b) std::copy_n(b, size(), x);
  Apply(CHOLMOD_A, x, &x_);
}

void SupernodalCholesky::SolveColumns(double* x, int num_columns) const {
  const int n = size();
  const std::size_t count = static_cast<std::size_t>(n) * num_columns;
  cholmod_dense b = DenseView(x, n, num_columns);
  if (!cholmod_solve2(CHOLMOD_A, factor_, &b, nullptr, &columns_x_, nullptr, &columns_y_, &columns_e_,
                      context_.get()))
    std::fill_n(x, count, std::numeric_limits<double>::quiet_NaN());
  else
    std::copy_n(static_cast<const double*>(columns_x_->x), count, x);
}

void SupernodalCholesky::Forward(double* v) const {
  Apply(CHOLMOD_P, v, &p_);
  Apply(CHOLMOD_L, v, &x_);
}

void SupernodalCholesky::Backward(double* v) const {
  Apply(CHOLMOD_Lt, v, &x_);
  Apply(CHOLMOD_Pt, v, &p_);
}

void SupernodalCholesky::SolveOnThreads(const double* b, double* x) {
  if (solver_ == nullptr) solver_ = std::make_unique<SupernodalSolver>(factor_, options_.num_threads);
  solver_->Solve(b, x);
}

}  // namespace internal
}  // namespace shellspace
