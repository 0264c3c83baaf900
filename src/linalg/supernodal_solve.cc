#include "linalg/supernodal_solve.h"

#include <algorithm>
#include <cstddef>
#include <cstring>
#include <numeric>
#include <string>

#include "shellspace/types.h"
#include "core/parallel.h"

namespace shellspace {
namespace internal {
namespace {

// The split stops once the threads are balanced within this or the top part holds more
// than this fraction of the work.
constexpr double kBalanced = 0.10;
constexpr double kMaxTopFraction = 0.15;
// The work of a supernode: the entries of L it reads (the diagonal block's lower
// triangle and the rows below) plus this many per row below, for that row's indexed
// scatter (forward) and gather (backward). A fit of the serial time per supernode on
// the faces' metric gave ~10 entries per row below (1.5 ns per entry, 7-14 ns per row);
// the split is the same from 6 to 10.
constexpr double kRowWork = 8.0;

// Deals the subtrees (their work) to `threads` threads, heaviest first, each to the
// least loaded thread (ties: the lower index). Returns the largest load; thread[i] is
// subtree i's thread.
double DealSubtrees(const std::vector<double>& work, int threads, std::vector<int>* thread) {
  std::vector<int> order(work.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return work[a] > work[b]; });
  std::vector<double> load(threads, 0.0);
  if (thread != nullptr) thread->assign(work.size(), 0);
  for (int i : order) {
    const int t = static_cast<int>(std::min_element(load.begin(), load.end()) - load.begin());
    load[t] += work[i];
    if (thread != nullptr) (*thread)[i] = t;
  }
  return *std::max_element(load.begin(), load.end());
}

// The dense kernels, written once and compiled twice on x86-64 (GCC, Clang): for the
// baseline (SSE2) and for AVX2, chosen at run time. Four doubles are one vector (a
// GCC/Clang extension); every operation is element-wise or a sum in a fixed order, and
// neither build has a fused multiply-add to contract to (x86-64 baseline, AVX2 without
// FMA), so both give the same bits.
typedef double Double4 __attribute__((vector_size(32)));
#define SHELLSPACE_KERNEL inline __attribute__((always_inline))

SHELLSPACE_KERNEL void Load(const double* p, Double4* v) { std::memcpy(v, p, sizeof(Double4)); }
SHELLSPACE_KERNEL void Store(const Double4& v, double* p) { std::memcpy(p, &v, sizeof(Double4)); }
SHELLSPACE_KERNEL double Sum(const Double4& v) { return (v[0] + v[1]) + (v[2] + v[3]); }

// t[i] +- (c0[i] a[0] + c1[i] a[1]) + (c2[i] a[2] + c3[i] a[3]), i < n.
template <bool kAdd>
SHELLSPACE_KERNEL void Update4(const double* c0, const double* c1, const double* c2, const double* c3, const double* a,
                               double* t, int n) {
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    Double4 v0, v1, v2, v3, x;
    Load(c0 + i, &v0), Load(c1 + i, &v1), Load(c2 + i, &v2), Load(c3 + i, &v3), Load(t + i, &x);
    const Double4 u = (v0 * a[0] + v1 * a[1]) + (v2 * a[2] + v3 * a[3]);
    Store(kAdd ? x + u : x - u, t + i);
  }
  for (; i < n; ++i) {
    const double u = (c0[i] * a[0] + c1[i] * a[1]) + (c2[i] * a[2] + c3[i] * a[3]);
    t[i] = kAdd ? t[i] + u : t[i] - u;
  }
}

// t[i] +- c[i] a, i < n.
template <bool kAdd>
SHELLSPACE_KERNEL void Update1(const double* c, double a, double* t, int n) {
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    Double4 v, x;
    Load(c + i, &v), Load(t + i, &x);
    Store(kAdd ? x + v * a : x - v * a, t + i);
  }
  for (; i < n; ++i) t[i] = kAdd ? t[i] + c[i] * a : t[i] - c[i] * a;
}

// d[k] += ck . t over i < n, k < 4.
SHELLSPACE_KERNEL void Dot4(const double* c0, const double* c1, const double* c2, const double* c3, const double* t,
                            int n, double* d) {
  Double4 s0 = {}, s1 = {}, s2 = {}, s3 = {};
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    Double4 v0, v1, v2, v3, x;
    Load(t + i, &x), Load(c0 + i, &v0), Load(c1 + i, &v1), Load(c2 + i, &v2), Load(c3 + i, &v3);
    s0 += v0 * x, s1 += v1 * x, s2 += v2 * x, s3 += v3 * x;
  }
  double d0 = Sum(s0), d1 = Sum(s1), d2 = Sum(s2), d3 = Sum(s3);
  for (; i < n; ++i) d0 += c0[i] * t[i], d1 += c1[i] * t[i], d2 += c2[i] * t[i], d3 += c3[i] * t[i];
  d[0] += d0, d[1] += d1, d[2] += d2, d[3] += d3;
}

// c . t over i < n.
SHELLSPACE_KERNEL double Dot1(const double* c, const double* t, int n) {
  Double4 s0 = {}, s1 = {};
  int i = 0;
  for (; i + 8 <= n; i += 8) {
    Double4 v0, v1, x0, x1;
    Load(c + i, &v0), Load(c + i + 4, &v1), Load(t + i, &x0), Load(t + i + 4, &x1);
    s0 += v0 * x0, s1 += v1 * x1;
  }
  double d = Sum(s0 + s1);
  for (; i < n; ++i) d += c[i] * t[i];
  return d;
}

// Supernode panel `l` (nsrow x nscol, column-major, leading dimension nsrow):
// y1 <- L11^{-1} y1, then e = L21 y1. Blocks of four columns, then single columns.
SHELLSPACE_KERNEL void Forward(const double* l, int nscol, int nsrow, double* y1, double* e) {
  const int below = nsrow - nscol;
  std::fill(e, e + below, 0.0);
  int j = 0;
  for (; j + 4 <= nscol; j += 4) {
    const double* c0 = l + static_cast<std::ptrdiff_t>(j) * nsrow;
    const double *c1 = c0 + nsrow, *c2 = c1 + nsrow, *c3 = c2 + nsrow;
    double a[4];
    a[0] = y1[j] / c0[j];
    a[1] = (y1[j + 1] - c0[j + 1] * a[0]) / c1[j + 1];
    a[2] = (y1[j + 2] - c0[j + 2] * a[0] - c1[j + 2] * a[1]) / c2[j + 2];
    a[3] = (y1[j + 3] - c0[j + 3] * a[0] - c1[j + 3] * a[1] - c2[j + 3] * a[2]) / c3[j + 3];
    std::copy(a, a + 4, y1 + j);
    const int next = j + 4;
    Update4<false>(c0 + next, c1 + next, c2 + next, c3 + next, a, y1 + next, nscol - next);
    Update4<true>(c0 + nscol, c1 + nscol, c2 + nscol, c3 + nscol, a, e, below);
  }
  for (; j < nscol; ++j) {
    const double* c = l + static_cast<std::ptrdiff_t>(j) * nsrow;
    const double a = y1[j] /= c[j];
    Update1<false>(c + j + 1, a, y1 + j + 1, nscol - j - 1);
    Update1<true>(c + nscol, a, e, below);
  }
}

// z1 <- L11^{-T} (z1 - L21^T g), the same blocks from the last column.
SHELLSPACE_KERNEL void Backward(const double* l, int nscol, int nsrow, double* z1, const double* g) {
  const int below = nsrow - nscol, blocked = nscol - nscol % 4;
  for (int j = nscol - 1; j >= blocked; --j) {
    const double* c = l + static_cast<std::ptrdiff_t>(j) * nsrow;
    z1[j] = (z1[j] - (Dot1(c + nscol, g, below) + Dot1(c + j + 1, z1 + j + 1, nscol - j - 1))) / c[j];
  }
  for (int j = blocked - 4; j >= 0; j -= 4) {
    const double* c0 = l + static_cast<std::ptrdiff_t>(j) * nsrow;
    const double *c1 = c0 + nsrow, *c2 = c1 + nsrow, *c3 = c2 + nsrow;
    double d[4] = {0.0, 0.0, 0.0, 0.0};
    const int next = j + 4;
    Dot4(c0 + nscol, c1 + nscol, c2 + nscol, c3 + nscol, g, below, d);
    Dot4(c0 + next, c1 + next, c2 + next, c3 + next, z1 + next, nscol - next, d);
    const double b3 = (z1[j + 3] - d[3]) / c3[j + 3];
    const double b2 = (z1[j + 2] - d[2] - c2[j + 3] * b3) / c2[j + 2];
    const double b1 = (z1[j + 1] - d[1] - c1[j + 2] * b2 - c1[j + 3] * b3) / c1[j + 1];
    z1[j] = (z1[j] - d[0] - c0[j + 1] * b1 - c0[j + 2] * b2 - c0[j + 3] * b3) / c0[j];
    z1[j + 1] = b1, z1[j + 2] = b2, z1[j + 3] = b3;
  }
}

void ForwardBaseline(const double* l, int nscol, int nsrow, double* y1, double* e) { Forward(l, nscol, nsrow, y1, e); }
void BackwardBaseline(const double* l, int nscol, int nsrow, double* z1, const double* g) {
  Backward(l, nscol, nsrow, z1, g);
}
#if defined(__x86_64__)
__attribute__((target("avx2"))) void ForwardAvx2(const double* l, int nscol, int nsrow, double* y1, double* e) {
  Forward(l, nscol, nsrow, y1, e);
}
__attribute__((target("avx2"))) void BackwardAvx2(const double* l, int nscol, int nsrow, double* z1,
                                                  const double* g) {
  Backward(l, nscol, nsrow, z1, g);
}
bool HasAvx2() {
  __builtin_cpu_init();
  return __builtin_cpu_supports("avx2");
}
#else
constexpr auto ForwardAvx2 = ForwardBaseline;
constexpr auto BackwardAvx2 = BackwardBaseline;
bool HasAvx2() { return false; }
#endif
#undef SHELLSPACE_KERNEL

}  // namespace

SupernodalSolver::SupernodalSolver(const cholmod_factor* factor, int num_threads)
    : factor_(factor),
      forward_(HasAvx2() ? ForwardAvx2 : ForwardBaseline),
      backward_(HasAvx2() ? BackwardAvx2 : BackwardBaseline) {
  if (factor == nullptr || !factor->is_super || !factor->is_ll || factor->xtype != CHOLMOD_REAL ||
      factor->dtype != CHOLMOD_DOUBLE || factor->itype != CHOLMOD_INT || factor->x == nullptr)
    throw Error("SupernodalSolver: needs a numeric supernodal LL^T factor (real, double, int indices)");
  n_ = static_cast<int>(factor->n);
  nsuper_ = static_cast<int>(factor->nsuper);
  super_ = static_cast<const int*>(factor->super);
  pi_ = static_cast<const int*>(factor->pi);
  px_ = static_cast<const int*>(factor->px);
  rows_ = static_cast<const int*>(factor->s);
  if (factor->Perm != nullptr) {
    const int* perm = static_cast<const int*>(factor->Perm);
    bool identity = true;
    for (int k = 0; k < n_ && identity; ++k) identity = perm[k] == k;
    if (!identity) perm_.assign(perm, perm + n_);
  }
  ChooseSplit(std::max(1, num_threads));
  y_.resize(n_);
  deferred_.resize(deferred_rows_.size());
  int below = 1;
  for (int s = 0; s < nsuper_; ++s) below = std::max(below, pi_[s + 1] - pi_[s] - (super_[s + 1] - super_[s]));
  scratch_.assign(split_.threads, std::vector<double>(below));
}

void SupernodalSolver::ChooseSplit(int num_threads) {
  // The supernodal tree (a parent's index is always larger: it holds a row below the
  // child's columns), the work and the subtrees' work.
  std::vector<int> column_super(n_), parent(nsuper_, -1);
  for (int s = 0; s < nsuper_; ++s)
    for (int k = super_[s]; k < super_[s + 1]; ++k) column_super[k] = s;
  std::vector<double> work(nsuper_), subtree(nsuper_);
  std::vector<std::vector<int>> children(nsuper_);
  double total = 0.0;
  for (int s = 0; s < nsuper_; ++s) {
    const int nscol = super_[s + 1] - super_[s], nsrow = pi_[s + 1] - pi_[s];
    work[s] = 0.5 * nscol * (nscol + 1.0) + (nscol + kRowWork) * static_cast<double>(nsrow - nscol);
    total += work[s];
    subtree[s] += work[s];
    if (nsrow > nscol) {
      parent[s] = column_super[rows_[pi_[s] + nscol]];
      subtree[parent[s]] += subtree[s];
      children[parent[s]].push_back(s);
    }
  }

  // Split the heaviest splittable subtree until balanced or the top is too heavy; keep
  // the best split (the serial solve, cost `total`, unless one beats it).
  std::vector<int> current, best;
  for (int s = 0; s < nsuper_; ++s)
    if (parent[s] < 0) current.push_back(s);
  double top = 0.0, best_cost = total;
  if (num_threads > 1) {
    std::vector<double> current_work;
    for (;;) {
      current_work.clear();
      for (int r : current) current_work.push_back(subtree[r]);
      const double max_load = DealSubtrees(current_work, num_threads, nullptr);
      if (max_load + top < best_cost) best_cost = max_load + top, best = current;
      if (max_load <= (1.0 + kBalanced) * (total - top) / num_threads || top > kMaxTopFraction * total) break;
      int heaviest = -1;
      for (std::size_t i = 0; i < current.size(); ++i)
        if (!children[current[i]].empty() && (heaviest < 0 || subtree[current[i]] > subtree[current[heaviest]]))
          heaviest = static_cast<int>(i);
      if (heaviest < 0) break;
      const int r = current[heaviest];
      current.erase(current.begin() + heaviest);
      current.insert(current.end(), children[r].begin(), children[r].end());
      top += work[r];
    }
  }

  // Deal the best split's subtrees; threads left without one are dropped.
  std::vector<int> root_thread;
  std::vector<double> best_work;
  for (int r : best) best_work.push_back(subtree[r]);
  if (!best.empty()) DealSubtrees(best_work, num_threads, &root_thread);
  std::vector<int> thread_index(num_threads, -1);
  int threads = 0;
  for (int t : root_thread)
    if (thread_index[t] < 0) thread_index[t] = threads++;
  std::vector<int> owner(nsuper_, -1);
  if (threads > 1) {
    std::vector<bool> is_root(nsuper_, false);
    for (std::size_t i = 0; i < best.size(); ++i) owner[best[i]] = thread_index[root_thread[i]], is_root[best[i]] = true;
    for (int s = nsuper_ - 1; s >= 0; --s)
      if (!is_root[s] && parent[s] >= 0) owner[s] = owner[parent[s]];
  } else {
    threads = 1;
  }

  split_ = SupernodalSplit();
  split_.threads = threads;
  thread_supernodes_.assign(threads > 1 ? threads : 0, {});
  std::vector<double> load(threads, 0.0);
  column_owner_.assign(n_, -1);
  deferred_offset_.assign(nsuper_, 0);
  top_supernodes_.clear();
  deferred_rows_.clear();
  deferred_before_.clear();
  for (int s = 0; s < nsuper_; ++s)
    for (int k = super_[s]; k < super_[s + 1]; ++k) column_owner_[k] = owner[s];
  double top_work = 0.0;
  for (int s = 0; s < nsuper_; ++s) {
    if (owner[s] < 0) {
      top_supernodes_.push_back(s);
      deferred_before_.push_back(static_cast<int>(deferred_rows_.size()));
      top_work += work[s];
      continue;
    }
    thread_supernodes_[owner[s]].push_back(s);
    load[owner[s]] += work[s];
    deferred_offset_[s] = static_cast<int>(deferred_rows_.size());
    const int nscol = super_[s + 1] - super_[s];
    for (int p = pi_[s] + nscol; p < pi_[s + 1]; ++p)
      if (column_owner_[rows_[p]] < 0) deferred_rows_.push_back(rows_[p]);
  }
  split_.subtrees = threads > 1 ? static_cast<int>(best.size()) : 0;
  split_.top_fraction = total > 0.0 ? top_work / total : 1.0;
  if (threads > 1) {
    const double mean = (total - top_work) / threads;
    split_.imbalance = *std::max_element(load.begin(), load.end()) / mean - 1.0;
  }
}

void SupernodalSolver::ForwardBlock(const double* lx, int s, double* y, double* e) const {
  const int k1 = super_[s];
  forward_(lx + px_[s], super_[s + 1] - k1, pi_[s + 1] - pi_[s], y + k1, e);
}

void SupernodalSolver::BackwardBlock(const double* lx, int s, double* z, double* g) const {
  const int k1 = super_[s], nscol = super_[s + 1] - k1, nsrow = pi_[s + 1] - pi_[s], below = nsrow - nscol;
  const int* rows = rows_ + pi_[s] + nscol;
  for (int i = 0; i < below; ++i) g[i] = z[rows[i]];
  backward_(lx + px_[s], nscol, nsrow, z + k1, g);
}

void SupernodalSolver::ForwardSubtrees(const double* lx, int thread) {
  double* y = y_.data();
  double* e = scratch_[thread].data();
  for (int s : thread_supernodes_[thread]) {
    ForwardBlock(lx, s, y, e);
    const int nscol = super_[s + 1] - super_[s], below = pi_[s + 1] - pi_[s] - nscol;
    const int* rows = rows_ + pi_[s] + nscol;
    double* slot = deferred_.data() + deferred_offset_[s];
    for (int i = 0; i < below; ++i) {
      if (column_owner_[rows[i]] == thread) {
        y[rows[i]] -= e[i];
      } else {
        *slot++ = e[i];
      }
    }
  }
}

void SupernodalSolver::ForwardTop(const double* lx) {
  double* y = y_.data();
  double* e = scratch_[0].data();
  std::size_t k = 0;
  for (std::size_t j = 0; j < top_supernodes_.size(); ++j) {
    for (; k < static_cast<std::size_t>(deferred_before_[j]); ++k) y[deferred_rows_[k]] -= deferred_[k];
    const int s = top_supernodes_[j];
    ForwardBlock(lx, s, y, e);
    const int nscol = super_[s + 1] - super_[s], below = pi_[s + 1] - pi_[s] - nscol;
    const int* rows = rows_ + pi_[s] + nscol;
    for (int i = 0; i < below; ++i) y[rows[i]] -= e[i];
  }
  for (; k < deferred_rows_.size(); ++k) y[deferred_rows_[k]] -= deferred_[k];
}

void SupernodalSolver::BackwardTop(const double* lx) {
  for (auto s = top_supernodes_.rbegin(); s != top_supernodes_.rend(); ++s)
    BackwardBlock(lx, *s, y_.data(), scratch_[0].data());
}

void SupernodalSolver::BackwardSubtrees(const double* lx, int thread) {
  const std::vector<int>& supernodes = thread_supernodes_[thread];
  for (auto s = supernodes.rbegin(); s != supernodes.rend(); ++s)
    BackwardBlock(lx, *s, y_.data(), scratch_[thread].data());
}

void SupernodalSolver::Solve(const double* b, double* x) {
  if (n_ == 0) return;
  const double* lx = static_cast<const double*>(factor_->x);
  if (perm_.empty()) {
    std::copy(b, b + n_, y_.begin());
  } else {
    for (int k = 0; k < n_; ++k) y_[k] = b[perm_[k]];
  }
  if (split_.threads > 1) RunOnThreads(split_.threads, [&](int t) { ForwardSubtrees(lx, t); });
  ForwardTop(lx);
  BackwardTop(lx);
  if (split_.threads > 1) RunOnThreads(split_.threads, [&](int t) { BackwardSubtrees(lx, t); });
  if (perm_.empty()) {
    std::copy(y_.begin(), y_.end(), x);
  } else {
    for (int k = 0; k < n_; ++k) x[perm_[k]] = y_[k];
  }
}

}  // namespace internal
}  // namespace shellspace
