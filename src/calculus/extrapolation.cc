#include "shellspace/extrapolation.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <deque>
#include <numeric>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/CholmodSupport>
#include <Eigen/Geometry>
#include <Eigen/QR>
#include <Eigen/SVD>
#include <ceres/ceres.h>
#include <cholmod.h>
#include <umfpack.h>
#if defined(__linux__)
#include <sys/mman.h>
#endif

#include "shellspace/bending_cost.h"
#include "shellspace/gauge.h"
#include "shellspace/membrane_cost.h"
#include "model/model_reduction.h"
#include "core/parallel.h"
#include "linalg/serial_threads.h"
#include "linalg/supernodal_solve.h"
#include "solvers/ceres_termination.h"

namespace shellspace {
namespace {

using internal::Clock;
using internal::ParallelFor;
using internal::RunOnThreads;
using internal::SecondsSince;

// ---------------------------------------------------------------------------------
// Element kernels. Each element of W[s_k, s_{k+1}] is evaluated from the Ceres
// functors' own code (ComputeMembraneRest + MembraneResiduals is MembraneCost,
// DihedralAngle + HingeStiffness + HingeBendingResidual is HingeBendingCost) with
// Jets. Vertex 0 of the element is held constant in both shapes (translation
// invariance: its derivatives are minus the sum of the others'); vertex i > 0,
// coordinate c, is Jet variable 3 (i - 1) + c. The rest quantities of s_k are Jets
// over s_k's vertices, computed once per step; for the Jacobian they are promoted to
// nested Jets whose outer (s_{k+1}) part is zero.

// flatten: inline the whole Jet arithmetic of an element kernel (GCC otherwise leaves
// the small Eigen kernels of the nested Jets as calls, about 3x slower). Not under the
// sanitizers, where inlining the instrumented nested Jets takes the compiler too long.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_UNDEFINED__)
#define SHELLSPACE_FLATTEN
#else
#define SHELLSPACE_FLATTEN __attribute__((flatten))
#endif

using MemInner = ceres::Jet<double, 6>;    // over the undeformed triangle s_k
using MemOuter = ceres::Jet<MemInner, 6>;  // over the deformed triangle s_{k+1}
using HingeInner = ceres::Jet<double, 9>;
using HingeOuter = ceres::Jet<HingeInner, 9>;

constexpr int kTriangleF = 9, kTriangleM = 81, kHingeF = 12, kHingeM = 144;

struct HingeRest {
  HingeInner angle, stiffness;
};

// Seeds the vertices of one shape (kVertices vertices, 3 coordinates) as first-order
// Jets: vertex 0 constant, vertex i > 0 coordinate c variable 3 (i - 1) + c.
template <typename J, int kVertices>
void SeedVariables(const std::array<const double*, kVertices>& vertices, J (*x)[3]) {
  for (int c = 0; c < 3; ++c) x[0][c] = J(vertices[0][c]);
  for (int i = 1; i < kVertices; ++i)
    for (int c = 0; c < 3; ++c) x[i][c] = J(vertices[i][c], 3 * (i - 1) + c);
}

// Seeds y as nested Jets that vary in the outer (deformed) part only.
template <typename Outer, int kVertices>
void SeedDeformedOuter(const std::array<const double*, kVertices>& vertices, Outer (*y)[3]) {
  using Inner = decltype(Outer().a);
  for (int c = 0; c < 3; ++c) y[0][c] = Outer(Inner(vertices[0][c]));
  for (int i = 1; i < kVertices; ++i)
    for (int c = 0; c < 3; ++c) y[i][c] = Outer(Inner(vertices[i][c]), 3 * (i - 1) + c);
}

// The gradient of an element cost with respect to the kV vertices of the seeded shape
// (3 kV entries) from its reduced gradient over vertices 1.. (translation invariance:
// vertex 0's is minus the sum of the others'). False if not finite.
template <int kVertices, typename Vector>
bool ExpandGradient(const Vector& reduced, double* f) {
  bool finite = true;
  for (int r = 3; r < 3 * kVertices; ++r) {
    f[r] = reduced[r - 3];
    finite = finite && std::isfinite(f[r]);
  }
  for (int c = 0; c < 3; ++c) {
    double sum = 0.0;
    for (int i = 1; i < kVertices; ++i) sum += f[3 * i + c];
    f[c] = -sum;
  }
  return finite;
}

// Fills the rows and columns of vertex 0 of an element matrix (row-major (3 kV)^2)
// whose other entries are set: each row and each column sums to zero over the
// vertices (translation invariance in both arguments).
template <int kVertices>
void CompleteTranslationInvariance(double* m) {
  constexpr int n = 3 * kVertices;
  for (int r = 3; r < n; ++r)
    for (int c = 0; c < 3; ++c) {
      double sum = 0.0;
      for (int j = 1; j < kVertices; ++j) sum += m[r * n + 3 * j + c];
      m[r * n + c] = -sum;
    }
  for (int c = 0; c < 3; ++c)
    for (int col = 0; col < n; ++col) {
      double sum = 0.0;
      for (int i = 1; i < kVertices; ++i) sum += m[(3 * i + c) * n + col];
      m[c * n + col] = -sum;
    }
}

// m = -J^T J (row-major (3 kV)^2) for residual Jets r[0..count) over vertices 1..
// of the element; false if not finite.
template <int kVertices, typename J>
bool NegativeGaussNewton(const J* r, int count, double* m) {
  constexpr int n = 3 * kVertices;
  bool finite = true;
  for (int a = 3; a < n; ++a)
    for (int b = 3; b < n; ++b) {
      double sum = 0.0;
      for (int i = 0; i < count; ++i) sum += r[i].v[a - 3] * r[i].v[b - 3];
      m[a * n + b] = -sum;
      finite = finite && std::isfinite(sum);
    }
  CompleteTranslationInvariance<kVertices>(m);
  return finite;
}

// Gradient (undeformed) and mixed Hessian m(r, col) = d2 c / (dx_r dy_col), row-major
// (3 kV)^2, from the nested-Jet cost c.
template <int kVertices, typename Outer>
bool ExtractMixed(const Outer& cost, double* f, double* m) {
  constexpr int n = 3 * kVertices;
  bool finite = ExpandGradient<kVertices>(cost.a.v, f);
  for (int col = 3; col < n; ++col) {
    const auto& d = cost.v[col - 3].v;  // d/dy_col of the gradient over x
    for (int r = 3; r < n; ++r) {
      m[r * n + col] = d[r - 3];
      finite = finite && std::isfinite(d[r - 3]);
    }
  }
  CompleteTranslationInvariance<kVertices>(m);
  return finite;
}

MembraneRest<MemInner> TriangleRest(const std::array<const double*, 3>& x) {
  MemInner jets[3][3];
  SeedVariables<MemInner, 3>(x, jets);
  return ComputeMembraneRest(jets[0], jets[1], jets[2]);
}

HingeRest HingeRestOf(const std::array<const double*, 4>& x) {
  HingeInner jets[4][3];
  SeedVariables<HingeInner, 4>(x, jets);
  return {DihedralAngle(jets[0], jets[1], jets[2], jets[3]), HingeStiffness(jets[0], jets[1], jets[2], jets[3])};
}

// The membrane element's d1 W (9) and, if m != nullptr, its mixed Hessian (81).
SHELLSPACE_FLATTEN bool TriangleElement(const MembraneRest<MemInner>& rest,
                                              const std::array<const double*, 3>& y, double mu, double lambda,
                                              double* f, double* m) {
  if (m == nullptr) {  // the deformed triangle in double (it does not vary)
    MemInner r[4];
    if (!MembraneResiduals(rest, y[0], y[1], y[2], mu, lambda, 1.0, r)) return false;
    const MemInner cost = internal::Constant<MemInner>(0.5) * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
    return ExpandGradient<3>(cost.v, f);
  }
  const MembraneRest<MemOuter> outer_rest{MemOuter(rest.l11), MemOuter(rest.l12), MemOuter(rest.l22),
                                          MemOuter(rest.area)};
  MemOuter yj[3][3], r[4];
  SeedDeformedOuter<MemOuter, 3>(y, yj);
  if (!MembraneResiduals(outer_rest, yj[0], yj[1], yj[2], mu, lambda, 1.0, r)) return false;
  const MemOuter cost = internal::Constant<MemOuter>(0.5) * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  return ExtractMixed<3>(cost, f, m);
}

// The hinge element's d1 (eta W_e) (12) and, if m != nullptr, its mixed Hessian (144).
SHELLSPACE_FLATTEN bool HingeElement(const HingeRest& rest, const std::array<const double*, 4>& y,
                                           double eta, double* f, double* m) {
  if (m == nullptr) {  // the deformed hinge in double (it does not vary)
    HingeInner r;
    if (!HingeBendingResidual(rest.angle, rest.stiffness, y[0], y[1], y[2], y[3], eta, &r)) return false;
    const HingeInner cost = internal::Constant<HingeInner>(0.5) * (r * r);
    return ExpandGradient<4>(cost.v, f);
  }
  HingeOuter yj[4][3], r;
  SeedDeformedOuter<HingeOuter, 4>(y, yj);
  if (!HingeBendingResidual(HingeOuter(rest.angle), HingeOuter(rest.stiffness), yj[0], yj[1], yj[2], yj[3], eta,
                            &r))
    return false;
  const HingeOuter cost = internal::Constant<HingeOuter>(0.5) * (r * r);
  return ExtractMixed<4>(cost, f, m);
}

// The gradient of W[x, y] with respect to the deformed vertices y of one element (for
// the constant term d2 W[s_{k-1}, s_k]): rest data of x in double, y seeded as Jets.
SHELLSPACE_FLATTEN bool TriangleDeformedGradient(const std::array<const double*, 3>& x,
                                                       const std::array<const double*, 3>& y, double mu,
                                                       double lambda, double* f) {
  const MembraneRest<double> rest = ComputeMembraneRest(x[0], x[1], x[2]);
  MemInner yj[3][3], r[4];
  SeedVariables<MemInner, 3>(y, yj);
  if (!MembraneResiduals(rest, yj[0], yj[1], yj[2], mu, lambda, 1.0, r)) return false;
  const MemInner cost = internal::Constant<MemInner>(0.5) * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  return ExpandGradient<3>(cost.v, f);
}

SHELLSPACE_FLATTEN bool HingeDeformedGradient(const std::array<const double*, 4>& x,
                                                    const std::array<const double*, 4>& y, double eta, double* f) {
  HingeInner yj[4][3], r;
  SeedVariables<HingeInner, 4>(y, yj);
  if (!HingeBendingResidual(DihedralAngle(x[0], x[1], x[2], x[3]), HingeStiffness(x[0], x[1], x[2], x[3]), yj[0],
                            yj[1], yj[2], yj[3], eta, &r))
    return false;
  const HingeInner cost = internal::Constant<HingeInner>(0.5) * (r * r);
  return ExpandGradient<4>(cost.v, f);
}

// M at s_{k+1} = s_k for one element: -J^T J, J the Jacobian of the element's
// residuals (MembraneResiduals, HingeBendingResidual) with respect to the deformed
// vertices at the rest state y = x. There every residual vanishes, so J^T J is the
// element's Hessian of W[x, .] at x exactly (the metric, ../shared/notes/energies.md),
// and d1 d2 W = -d2 d2 W on the diagonal: first-order Jets give M there.
SHELLSPACE_FLATTEN bool TriangleMetric(const std::array<const double*, 3>& x, double mu, double lambda,
                                             double* m) {
  const MembraneRest<double> rest = ComputeMembraneRest(x[0], x[1], x[2]);
  MemInner yj[3][3], r[4];
  SeedVariables<MemInner, 3>(x, yj);
  if (!MembraneResiduals(rest, yj[0], yj[1], yj[2], mu, lambda, 1.0, r)) return false;
  return NegativeGaussNewton<3>(r, 4, m);
}

SHELLSPACE_FLATTEN bool HingeMetric(const std::array<const double*, 4>& x, double eta, double* m) {
  HingeInner yj[4][3], r;
  SeedVariables<HingeInner, 4>(x, yj);
  if (!HingeBendingResidual(DihedralAngle(x[0], x[1], x[2], x[3]), HingeStiffness(x[0], x[1], x[2], x[3]), yj[0],
                            yj[1], yj[2], yj[3], eta, &r))
    return false;
  return NegativeGaussNewton<4>(&r, 1, m);
}

// ---------------------------------------------------------------------------------
// The sparsity structure of F's Jacobian M for one topology: a 3 x 3 block for every
// ordered pair of vertices (a, b) that share a triangle or (if bending) a hinge, and
// the lists that gather F and the blocks from the stored element results.

class SystemStructure {
 public:
  // The elements of `model` (model_reduction.h): with fixed vertices only those that
  // touch a free vertex, whose F rows and M blocks are then exact for the free
  // vertices (the fixed ones' rows, reaction forces, are left incomplete and unused).
  SystemStructure(const Topology& topology, const internal::ActiveModel& model)
      : num_vertices_(topology.num_vertices) {
    triangles_.reserve(model.faces.size());
    hinges_.reserve(model.hinges.size());
    for (int f : model.faces) triangles_.push_back({topology.faces(f, 0), topology.faces(f, 1), topology.faces(f, 2)});
    for (int e : model.hinges) {
      const Hinge& h = topology.hinges[e];
      hinges_.push_back({h.i, h.j, h.k, h.l});
    }
    hinge_f_base_ = kTriangleF * triangles_.size();
    hinge_m_base_ = kTriangleM * triangles_.size();

    // Unique blocks per row, ascending columns: the element vertex pairs bucketed by
    // row (counting sort, each remembering its pair), then each row deduplicated and
    // sorted, and every pair given its row's block.
    std::vector<int> start(num_vertices_ + 1, 0), cols, pair_of;
    for (const auto& t : triangles_)
      for (int v : t) start[v + 1] += 3;
    for (const auto& h : hinges_)
      for (int v : h) start[v + 1] += 4;
    for (int a = 0; a < num_vertices_; ++a) start[a + 1] += start[a];
    cols.resize(start.back());
    pair_of.resize(start.back());
    std::vector<int> fill(start.begin(), start.end() - 1);
    int pair = 0;  // ordinal of the pair (i, j) of an element: triangles, then hinges
    auto add_pairs = [&](const int* v, int count) {
      for (int i = 0; i < count; ++i)
        for (int j = 0; j < count; ++j, ++pair) {
          pair_of[fill[v[i]]] = pair;
          cols[fill[v[i]]++] = v[j];
        }
    };
    for (const auto& t : triangles_) add_pairs(t.data(), 3);
    for (const auto& h : hinges_) add_pairs(h.data(), 4);
    // (Duplicates dropped by a last-row stamp first: the rows repeat each neighbour
    // once per shared element, ~3x.)
    row_start_.assign(num_vertices_ + 1, 0);
    block_col_.reserve(cols.size() / 2);
    pair_block_.resize(pair);
    std::vector<int> stamp(num_vertices_, -1), block_of(num_vertices_, -1);
    for (int a = 0; a < num_vertices_; ++a) {
      const size_t first = block_col_.size();
      for (int k = start[a]; k < start[a + 1]; ++k)
        if (stamp[cols[k]] != a) stamp[cols[k]] = a, block_col_.push_back(cols[k]);
      std::sort(block_col_.begin() + first, block_col_.end());
      row_start_[a + 1] = static_cast<int>(block_col_.size());
      for (std::size_t b = first; b < block_col_.size(); ++b) block_of[block_col_[b]] = static_cast<int>(b);
      for (int k = start[a]; k < start[a + 1]; ++k) pair_block_[pair_of[k]] = block_of[cols[k]];
    }

    // The F gather list, by counting sort (sources per vertex, in element order).
    f_start_.assign(num_vertices_ + 1, 0);
    ForEachElementVertex([this](int a, std::size_t) { ++f_start_[a + 1]; });
    for (int a = 0; a < num_vertices_; ++a) f_start_[a + 1] += f_start_[a];
    f_source_.resize(f_start_.back());
    std::vector<int> f_fill(f_start_.begin(), f_start_.end() - 1);
    ForEachElementVertex([&](int a, std::size_t f_offset) { f_source_[f_fill[a]++] = f_offset; });
  }

  int num_vertices() const { return num_vertices_; }
  int num_blocks() const { return static_cast<int>(block_col_.size()); }
  const std::vector<std::array<int, 3>>& triangles() const { return triangles_; }
  const std::vector<std::array<int, 4>>& hinges() const { return hinges_; }
  std::size_t element_f_size() const { return hinge_f_base_ + kHingeF * hinges_.size(); }
  std::size_t element_m_size() const { return hinge_m_base_ + kHingeM * hinges_.size(); }
  std::size_t hinge_f_base() const { return hinge_f_base_; }
  std::size_t hinge_m_base() const { return hinge_m_base_; }
  int row_start(int a) const { return row_start_[a]; }
  // The block of element vertex pair (i, j) (i: row, undeformed; j: column, deformed)
  // of triangle e or hinge e.
  int triangle_block(std::size_t e, int i, int j) const { return pair_block_[9 * e + 3 * i + j]; }
  int hinge_block(std::size_t e, int i, int j) const { return pair_block_[9 * triangles_.size() + 16 * e + 4 * i + j]; }
  int block_col(int block) const { return block_col_[block]; }
  // The index of block (a, b), or -1 if a and b share no element.
  int BlockIndex(int a, int b) const {
    const auto first = block_col_.begin() + row_start_[a], last = block_col_.begin() + row_start_[a + 1];
    const auto it = std::lower_bound(first, last, b);
    return it != last && *it == b ? static_cast<int>(it - block_col_.begin()) : -1;
  }

  // F = constant + sum of the element gradients gathered per vertex.
  void GatherResidual(int num_threads, const Eigen::VectorXd& constant, const std::vector<double>& element_f,
                      Eigen::VectorXd* residual) const {
    ParallelFor(num_threads, num_vertices_, [&](int, int begin, int end) {
      for (int a = begin; a < end; ++a) {
        double sum[3] = {constant[3 * a], constant[3 * a + 1], constant[3 * a + 2]};
        for (int s = f_start_[a]; s < f_start_[a + 1]; ++s) {
          const double* f = element_f.data() + f_source_[s];
          sum[0] += f[0], sum[1] += f[1], sum[2] += f[2];
        }
        for (int c = 0; c < 3; ++c) (*residual)[3 * a + c] = sum[c];
      }
    });
  }

  // Adds element matrices to the 3 x 3 blocks of M (row-major, 9 per block), owner
  // computes: thread t of min(num_threads, m / 128) owns the rows of vertices
  // [m t / T, m (t + 1) / T) and adds, in element order, the owned rows of every
  // element with an owned vertex. The sums are thus the same, bit for bit, for any
  // number of threads. triangle(t, e, buffer) and hinge(t, e, buffer) give the element's
  // (3 kV)^2 row-major matrix (row i: undeformed vertex i; column j: deformed vertex j),
  // stored or computed into `buffer` (kHingeM doubles); an element straddling two
  // threads is asked for by both.
  template <typename TriangleMatrix, typename HingeMatrix>
  void AddElementBlocks(int num_threads, const TriangleMatrix& triangle, const HingeMatrix& hinge,
                        std::vector<double>* blocks) const {
    const int m = num_vertices_;
    const int threads = std::max(1, std::min(num_threads, m / 128));
    RunOnThreads(threads, [&](int t) {
      const int begin = static_cast<int>(static_cast<long long>(m) * t / threads);
      const int end = static_cast<int>(static_cast<long long>(m) * (t + 1) / threads);
      auto owned = [begin, end](int v) { return v >= begin && v < end; };
      // Adds rows 3i.. of the element matrix, column vertex j, to their block.
      auto add = [blocks](int block, const double* source, int stride) {
        double* b = blocks->data() + 9 * static_cast<std::size_t>(block);
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) b[3 * r + c] += source[r * stride + c];
      };
      double buffer[kHingeM];
      for (std::size_t e = 0; e < triangles_.size(); ++e) {
        const auto& v = triangles_[e];
        if (!owned(v[0]) && !owned(v[1]) && !owned(v[2])) continue;
        const double* element = triangle(t, e, buffer);
        for (int i = 0; i < 3; ++i)
          if (owned(v[i]))
            for (int j = 0; j < 3; ++j) add(triangle_block(e, i, j), element + 3 * i * 9 + 3 * j, 9);
      }
      for (std::size_t e = 0; e < hinges_.size(); ++e) {
        const auto& v = hinges_[e];
        if (!owned(v[0]) && !owned(v[1]) && !owned(v[2]) && !owned(v[3])) continue;
        const double* element = hinge(t, e, buffer);
        for (int i = 0; i < 4; ++i)
          if (owned(v[i]))
            for (int j = 0; j < 4; ++j) add(hinge_block(e, i, j), element + 3 * i * 12 + 3 * j, 12);
      }
    });
  }

 private:
  // fn(vertex, offset of its 3 gradient entries) for every vertex of every element.
  template <typename Fn>
  void ForEachElementVertex(const Fn& fn) const {
    for (std::size_t e = 0; e < triangles_.size(); ++e)
      for (int i = 0; i < 3; ++i) fn(triangles_[e][i], kTriangleF * e + 3 * i);
    for (std::size_t e = 0; e < hinges_.size(); ++e)
      for (int i = 0; i < 4; ++i) fn(hinges_[e][i], hinge_f_base_ + kHingeF * e + 3 * i);
  }
  int num_vertices_;
  std::vector<std::array<int, 3>> triangles_;
  std::vector<std::array<int, 4>> hinges_;
  std::size_t hinge_f_base_ = 0, hinge_m_base_ = 0;
  std::vector<int> row_start_, block_col_;
  std::vector<int> pair_block_;  // per element vertex pair (i, j): triangles, then hinges
  std::vector<int> f_start_;
  std::vector<std::size_t> f_source_;
};

// Evaluates F and the blocks of its Jacobian for one step. Owns the element results.
class SystemEvaluator {
 public:
  SystemEvaluator(const SystemStructure* structure, const Material& material, int num_threads)
      : structure_(structure), material_(material), num_threads_(std::max(1, num_threads)) {
    element_f_.resize(structure->element_f_size());
    residual_.resize(3 * structure->num_vertices());
    constant_.resize(3 * structure->num_vertices());
  }

  // A new step: rest data of s_k = current and the constant term d2 W[previous, current]
  // (the element gradients with respect to the deformed shape, gathered like F).
  void SetStep(const Positions& previous, const Positions& current) {
    const auto start = Clock::now();
    const auto& triangles = structure_->triangles();
    const auto& hinges = structure_->hinges();
    triangle_rest_.resize(triangles.size());
    hinge_rest_.resize(hinges.size());
    auto x = [&previous](int v) { return previous.data() + 3 * v; };
    auto y = [&current](int v) { return current.data() + 3 * v; };
    std::vector<int> ok(num_threads_, 1);
    ParallelFor(num_threads_, static_cast<int>(triangles.size()), [&](int thread, int begin, int end) {
      for (int e = begin; e < end; ++e) {
        const auto& t = triangles[e];
        triangle_rest_[e] = TriangleRest({y(t[0]), y(t[1]), y(t[2])});
        const bool good = std::isfinite(triangle_rest_[e].l22.a) && triangle_rest_[e].area.a > 0.0 &&
                          TriangleDeformedGradient({x(t[0]), x(t[1]), x(t[2])}, {y(t[0]), y(t[1]), y(t[2])},
                                                   material_.mu, material_.lambda, element_f_.data() + kTriangleF * e);
        ok[thread] = ok[thread] && good;
      }
    });
    ParallelFor(num_threads_, static_cast<int>(hinges.size()), [&](int thread, int begin, int end) {
      for (int e = begin; e < end; ++e) {
        const auto& h = hinges[e];
        hinge_rest_[e] = HingeRestOf({y(h[0]), y(h[1]), y(h[2]), y(h[3])});
        const bool good = HingeDeformedGradient(
            {x(h[0]), x(h[1]), x(h[2]), x(h[3])}, {y(h[0]), y(h[1]), y(h[2]), y(h[3])}, material_.bending_weight,
            element_f_.data() + structure_->hinge_f_base() + kHingeF * static_cast<std::size_t>(e));
        ok[thread] = ok[thread] && good;
      }
    });
    if (!std::all_of(ok.begin(), ok.end(), [](int v) { return v != 0; }))
      throw Error("extrapolation: W[s_{k-1}, s_k] is not finite (degenerate triangle in s_{k-1} or s_k)");
    structure_->GatherResidual(num_threads_, Eigen::VectorXd::Zero(residual_.size()), element_f_, &constant_);
    seconds_ += SecondsSince(start);
  }

  // F (and the Jacobian blocks if `jacobian`) at y (3m doubles); false if an element
  // is degenerate or gives non-finite values there.
  bool Evaluate(const double* y, bool jacobian) {
    const auto start = Clock::now();
    if (jacobian && element_m_.size() != structure_->element_m_size()) {
      element_m_.resize(structure_->element_m_size());
      blocks_.resize(9 * static_cast<std::size_t>(structure_->num_blocks()));
    }
    const auto& triangles = structure_->triangles();
    const auto& hinges = structure_->hinges();
    auto p = [y](int v) { return y + 3 * v; };
    std::vector<int> ok(num_threads_, 1);
    ParallelFor(num_threads_, static_cast<int>(triangles.size()), [&](int thread, int begin, int end) {
      bool good = true;
      for (int e = begin; e < end && good; ++e) {
        const auto& t = triangles[e];
        good = TriangleElement(triangle_rest_[e], {p(t[0]), p(t[1]), p(t[2])}, material_.mu, material_.lambda,
                               element_f_.data() + kTriangleF * e,
                               jacobian ? element_m_.data() + kTriangleM * static_cast<std::size_t>(e) : nullptr);
      }
      ok[thread] = ok[thread] && good;
    });
    ParallelFor(num_threads_, static_cast<int>(hinges.size()), [&](int thread, int begin, int end) {
      bool good = true;
      for (int e = begin; e < end && good; ++e) {
        const auto& h = hinges[e];
        good = HingeElement(
            hinge_rest_[e], {p(h[0]), p(h[1]), p(h[2]), p(h[3])}, material_.bending_weight,
            element_f_.data() + structure_->hinge_f_base() + kHingeF * static_cast<std::size_t>(e),
            jacobian ? element_m_.data() + structure_->hinge_m_base() + kHingeM * static_cast<std::size_t>(e)
                     : nullptr);
      }
      ok[thread] = ok[thread] && good;
    });
    const bool good = std::all_of(ok.begin(), ok.end(), [](int v) { return v != 0; });
    if (good) {
      structure_->GatherResidual(num_threads_, constant_, element_f_, &residual_);
      if (jacobian) {
        std::fill(blocks_.begin(), blocks_.end(), 0.0);
        structure_->AddElementBlocks(
            num_threads_, [this](int, std::size_t e, double*) { return element_m_.data() + kTriangleM * e; },
            [this](int, std::size_t e, double*) {
              return element_m_.data() + structure_->hinge_m_base() + kHingeM * e;
            },
            &blocks_);
      }
    }
    seconds_ += SecondsSince(start);
    return good;
  }

  // The Jacobian blocks at s_{k+1} = `shape` = s_k (the shape of SetStep's
  // `current`): M(s_k) = -G_k, from the metric kernels (first-order Jets). Leaves the
  // residual unchanged. False if not finite.
  // Computed straight into the blocks by SystemStructure::AddElementBlocks (an element
  // straddling two threads is evaluated by both): the element buffer (33 MB on the
  // faces, fresh pages on every step: 27 ms against 7 ms when recycled) is not needed.
  bool EvaluateJacobianAtRest(const Positions& shape) {
    const auto start = Clock::now();
    const SystemStructure& s = *structure_;
    blocks_.assign(9 * static_cast<std::size_t>(s.num_blocks()), 0.0);
    auto p = [&shape](int v) { return shape.data() + 3 * v; };
    std::vector<int> ok(num_threads_, 1);
    s.AddElementBlocks(
        num_threads_,
        [&](int t, std::size_t e, double* buffer) {
          const auto& v = s.triangles()[e];
          ok[t] &= TriangleMetric({p(v[0]), p(v[1]), p(v[2])}, material_.mu, material_.lambda, buffer);
          return buffer;
        },
        [&](int t, std::size_t e, double* buffer) {
          const auto& v = s.hinges()[e];
          ok[t] &= HingeMetric({p(v[0]), p(v[1]), p(v[2]), p(v[3])}, material_.bending_weight, buffer);
          return buffer;
        },
        &blocks_);
    seconds_ += SecondsSince(start);
    return std::all_of(ok.begin(), ok.end(), [](int v) { return v != 0; });
  }

  const SystemStructure& structure() const { return *structure_; }
  const Eigen::VectorXd& residual() const { return residual_; }
  // Block b of M, 3 x 3 row-major: dF_a / dy_b for (a, b) = block b's row and column.
  const double* block(int b) const { return blocks_.data() + 9 * static_cast<std::size_t>(b); }
  const std::vector<double>& blocks() const { return blocks_; }
  bool has_jacobian() const { return !blocks_.empty(); }
  double seconds() const { return seconds_; }
  int num_threads() const { return num_threads_; }

 private:
  const SystemStructure* structure_;
  Material material_;
  int num_threads_;
  Eigen::VectorXd constant_, residual_;
  std::vector<MembraneRest<MemInner>> triangle_rest_;
  std::vector<HingeRest> hinge_rest_;
  std::vector<double> element_f_, element_m_, blocks_;
  double seconds_ = 0.0;
};

// ---------------------------------------------------------------------------------
// Shared helpers.

void CheckShape(const Topology& topology, const Positions& shape, const std::string& name) {
  if (shape.rows() != topology.num_vertices)
    throw Error("extrapolation: " + name + " has " + std::to_string(shape.rows()) + " vertices, the topology " +
                std::to_string(topology.num_vertices));
  if (!shape.allFinite()) throw Error("extrapolation: " + name + " has non-finite coordinates");
}

// The elements a step needs: with fixed vertices, those touching a free one.
internal::ActiveModel ActiveModelOf(const Topology& topology, const Material& material,
                                    const std::vector<bool>& fixed) {
  return internal::FindActiveModel(topology, fixed, true, material.bending_weight > 0.0);
}

void CheckOptions(const Topology& topology, const ExtrapolationOptions& options) {
  if (!options.fixed.empty() && static_cast<int>(options.fixed.size()) != topology.num_vertices)
    throw Error("extrapolation: the fixed-vertex mask has " + std::to_string(options.fixed.size()) +
                " entries for " + std::to_string(topology.num_vertices) + " vertices");
  if (!(options.relative_tolerance >= 0.0) || !(options.absolute_tolerance >= 0.0) ||
      !std::isfinite(options.relative_tolerance) || !std::isfinite(options.absolute_tolerance))
    throw Error("extrapolation: tolerances must be finite and >= 0");
  if (options.max_iterations < 1) throw Error("extrapolation: max_iterations must be >= 1");
  if (options.max_quasi_newton_iterations < 0) throw Error("extrapolation: max_quasi_newton_iterations must be >= 0");
}

bool IsFixed(const std::vector<bool>& fixed, int v) { return !fixed.empty() && fixed[v]; }

// |F|_inf over the coordinates of the non-fixed vertices.
double ResidualNorm(const Eigen::VectorXd& f, const std::vector<bool>& fixed) {
  double norm = 0.0;
  for (Eigen::Index v = 0; v < f.size() / 3; ++v)
    if (!IsFixed(fixed, static_cast<int>(v)))
      norm = std::max({norm, std::abs(f[3 * v]), std::abs(f[3 * v + 1]), std::abs(f[3 * v + 2])});
  return norm;
}

// 1/2 |F|^2 over the same coordinates (the merit function of the line search).
double Merit(const Eigen::VectorXd& f, const std::vector<bool>& fixed) {
  double sum = 0.0;
  for (Eigen::Index v = 0; v < f.size() / 3; ++v)
    if (!IsFixed(fixed, static_cast<int>(v))) sum += f.segment<3>(3 * v).squaredNorm();
  return 0.5 * sum;
}

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

// ---------------------------------------------------------------------------------
// Newton with a sparse LU of the reduced system Q^T M P.

class UmfpackLu {
 public:
  // UMFPACK chooses its symmetric strategy for the structurally symmetric P^T M P.
  // METIS ordering: 25% fewer flops than AMD on the faces (1.75e9 vs 2.34e9). No
  // iterative refinement: Newton corrects the solve's error in its next iteration.
  UmfpackLu() {
    umfpack_di_defaults(control_);
    control_[UMFPACK_ORDERING] = UMFPACK_ORDERING_METIS;
    control_[UMFPACK_IRSTEP] = 0;
  }
  ~UmfpackLu() {
    if (numeric_) umfpack_di_free_numeric(&numeric_);
    if (symbolic_) umfpack_di_free_symbolic(&symbolic_);
  }
  UmfpackLu(const UmfpackLu&) = delete;
  UmfpackLu& operator=(const UmfpackLu&) = delete;

  // Symbolic analysis on the first call, numeric factorization on every call.
  bool Factorize(int n, const std::vector<int>& ap, const std::vector<int>& ai, const std::vector<double>& ax) {
    if (!symbolic_ && umfpack_di_symbolic(n, n, ap.data(), ai.data(), ax.data(), &symbolic_, control_, info_) !=
                          UMFPACK_OK) {
      // UMFPACK built without METIS: fall back to AMD.
      control_[UMFPACK_ORDERING] = UMFPACK_ORDERING_AMD;
      if (symbolic_) umfpack_di_free_symbolic(&symbolic_);
      if (umfpack_di_symbolic(n, n, ap.data(), ai.data(), ax.data(), &symbolic_, control_, info_) != UMFPACK_OK)
        return false;
    }
    if (numeric_) umfpack_di_free_numeric(&numeric_);
    const int status = umfpack_di_numeric(ap.data(), ai.data(), ax.data(), symbolic_, &numeric_, control_, info_);
    return status == UMFPACK_OK;  // UMFPACK_WARNING_singular_matrix is not OK
  }
  bool Solve(const std::vector<int>& ap, const std::vector<int>& ai, const std::vector<double>& ax,
             const Eigen::VectorXd& b, Eigen::VectorXd* x) {
    x->resize(b.size());
    return umfpack_di_solve(UMFPACK_A, ap.data(), ai.data(), ax.data(), x->data(), b.data(), numeric_, control_,
                            info_) == UMFPACK_OK;
  }
  double rcond() const { return info_[UMFPACK_RCOND]; }

 private:
  double control_[UMFPACK_CONTROL];
  double info_[UMFPACK_INFO];
  void* symbolic_ = nullptr;
  void* numeric_ = nullptr;
};

// -Q^T F for the DOFs `rows` (Q their bases).
Eigen::VectorXd NegativeReducedResidual(const VertexDofs& rows, const Eigen::VectorXd& f) {
  Eigen::VectorXd rhs(rows.num_dofs);
  for (int a = 0; a < static_cast<int>(rows.dims.size()); ++a) {
    const Eigen::Vector3d fa = f.segment<3>(3 * a);
    for (int ii = 0; ii < rows.dims[a]; ++ii) rhs[rows.offset[a] + ii] = -rows.basis[a].col(ii).dot(fa);
  }
  return rhs;
}

// The reduced Jacobian Q^T M P in compressed-column form, pattern built once per step.
class ReducedJacobian {
 public:
  ReducedJacobian(const SystemStructure& structure, const VertexDofs& rows, const VertexDofs& cols)
      : structure_(structure), rows_(rows), cols_(cols) {
    const int m = structure.num_vertices();
    n_ = cols.num_dofs;
    map_.assign(9 * static_cast<std::size_t>(structure.num_blocks()), -1);
    ap_.assign(n_ + 1, 0);
    ai_.reserve(9 * static_cast<std::size_t>(structure.num_blocks()));
    int nnz = 0;
    // Column block b lists the row blocks a of the blocks (a, b); the block pattern
    // is symmetric, so they are row b's columns, ascending.
    for (int b = 0; b < m; ++b) {
      for (int jj = 0; jj < cols.dims[b]; ++jj) {
        ap_[cols.offset[b] + jj] = nnz;
        for (int k = structure.row_start(b); k < structure.row_start(b + 1); ++k) {
          const int a = structure.block_col(k);
          const int block = structure.BlockIndex(a, b);
          for (int ii = 0; ii < rows.dims[a]; ++ii) {
            ai_.push_back(rows.offset[a] + ii);
            map_[9 * static_cast<std::size_t>(block) + 3 * ii + jj] = nnz++;
          }
        }
      }
    }
    ap_[n_] = nnz;
    ax_.assign(nnz, 0.0);
    identity_.resize(m);
    for (int v = 0; v < m; ++v)
      identity_[v] = rows.dims[v] == 3 && cols.dims[v] == 3 && rows.basis[v] == Eigen::Matrix3d::Identity() &&
                     cols.basis[v] == Eigen::Matrix3d::Identity();
  }

  int size() const { return n_; }

  // Q^T M P, times `scale`.
  void Assemble(const SystemEvaluator& evaluator, double scale = 1.0) {
    // Rows in parallel: every block has its own value positions.
    ParallelFor(evaluator.num_threads(), structure_.num_vertices(), [&](int, int begin, int end) {
      for (int a = begin; a < end; ++a) AssembleRow(evaluator, scale, a);
    });
  }

  // -Q^T F.
  Eigen::VectorXd NegativeReducedResidual(const Eigen::VectorXd& f) const {
    return shellspace::NegativeReducedResidual(rows_, f);
  }

  const std::vector<int>& ap() const { return ap_; }
  const std::vector<int>& ai() const { return ai_; }
  const std::vector<double>& ax() const { return ax_; }

 private:
  void AssembleRow(const SystemEvaluator& evaluator, double scale, int a) {
    if (rows_.dims[a] == 0) return;
    for (int k = structure_.row_start(a); k < structure_.row_start(a + 1); ++k) {
      const int b = structure_.block_col(k);
      if (cols_.dims[b] == 0) continue;
      const double* block = evaluator.block(k);
      const int* map = map_.data() + 9 * static_cast<std::size_t>(k);
      if (identity_[a] && identity_[b]) {
        for (int i = 0; i < 9; ++i) ax_[map[i]] = scale * block[i];
        continue;
      }
      const Eigen::Matrix3d reduced =
          rows_.basis[a].transpose() * Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(block) *
          cols_.basis[b];
      for (int ii = 0; ii < rows_.dims[a]; ++ii)
        for (int jj = 0; jj < cols_.dims[b]; ++jj) ax_[map[3 * ii + jj]] = scale * reduced(ii, jj);
    }
  }

  const SystemStructure& structure_;
  const VertexDofs& rows_;
  const VertexDofs& cols_;
  int n_ = 0;
  std::vector<int> ap_, ai_;
  std::vector<double> ax_;
  std::vector<int> map_;
  std::vector<bool> identity_;
};

// y + alpha P dz.
void ApplyStep(const VertexDofs& dofs, const Eigen::VectorXd& dz, double alpha, Positions* y) {
  for (int v = 0; v < static_cast<int>(dofs.dims.size()); ++v) {
    if (dofs.dims[v] == 0) continue;
    const Eigen::Vector3d d = dofs.basis[v].leftCols(dofs.dims[v]) * dz.segment(dofs.offset[v], dofs.dims[v]);
    y->row(v) += alpha * d.transpose();
  }
}

// How well Q^T F = 0 determines F = 0, for Q = `dofs` (the coordinates kept as
// equations; fixed vertices have none). F is orthogonal to the rigid motions at s_k
// that vanish on the fixed vertices, k of them per component, and the gauge drops k
// coordinates per component; Q^T F = 0 implies F = 0 iff G = N^T D is non-singular,
// N the k rigid fields restricted to the free coordinates, D the dropped coordinate
// directions. Returns min over components of sigma_min(G) / sigma_max(G) (1 where
// nothing is dropped; 0 if the counts differ), rotations scaled by the component size.
double GaugeEquivalence(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                        const VertexDofs& dofs) {
  using Matrix36 = Eigen::Matrix<double, 3, 6>;
  std::vector<std::vector<int>> members(topology.num_components);
  for (int v = 0; v < topology.num_vertices; ++v) members[topology.vertex_component[v]].push_back(v);
  double worst = 1.0;
  for (const std::vector<int>& vertices : members) {
    Eigen::RowVector3d centroid = Eigen::RowVector3d::Zero();
    Eigen::AlignedBox3d box;
    for (int v : vertices) {
      centroid += current.row(v);
      box.extend(current.row(v).transpose());
    }
    centroid /= static_cast<double>(vertices.size());
    const double size = std::max(box.diagonal().norm(), 1e-300);
    auto rigid = [&](int v) {  // the 6 rigid fields at vertex v: translations, rotations / size
      Matrix36 r;
      const Eigen::Vector3d x = (current.row(v) - centroid).transpose() / size;
      r.leftCols<3>().setIdentity();
      r.rightCols<3>() << 0, x.z(), -x.y(), -x.z(), 0, x.x(), x.y(), -x.x(), 0;  // w x x = -[x]_x w
      return r;
    };
    std::vector<int> fixed_vertices;
    int dropped = 0;
    for (int v : vertices) {
      if (IsFixed(fixed, v)) fixed_vertices.push_back(v);
      else dropped += 3 - dofs.dims[v];
    }
    // N: the rigid motions that vanish on the fixed vertices.
    Eigen::MatrixXd null_space = Eigen::MatrixXd::Identity(6, 6);
    if (!fixed_vertices.empty()) {
      Eigen::MatrixXd on_fixed(3 * fixed_vertices.size(), 6);
      for (std::size_t i = 0; i < fixed_vertices.size(); ++i) on_fixed.middleRows<3>(3 * i) = rigid(fixed_vertices[i]);
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(on_fixed, Eigen::ComputeFullV);
      const Eigen::VectorXd& sigma = svd.singularValues();
      int rank = 0;
      while (rank < sigma.size() && sigma[rank] > 1e-9 * sigma[0]) ++rank;
      null_space = svd.matrixV().rightCols(6 - rank);
    }
    if (dropped != null_space.cols()) return 0.0;
    if (dropped == 0) continue;
    Eigen::MatrixXd g(dropped, dropped);
    int row = 0;
    for (int v : vertices) {
      if (IsFixed(fixed, v)) continue;
      for (int d = dofs.dims[v]; d < 3; ++d) g.row(row++) = dofs.basis[v].col(d).transpose() * rigid(v) * null_space;
    }
    const Eigen::VectorXd sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(g).singularValues();
    worst = std::min(worst, sigma[sigma.size() - 1] / sigma[0]);
  }
  return worst;
}

// The change of F from rounding s_{k+1} to double: F cannot be resolved below
// about eps * max_i sum_j |M_ij| |y_j| (rows of the non-fixed vertices), times a
// safety factor of 2.
double RoundingFloor(const SystemEvaluator& evaluator, const double* y, const std::vector<bool>& fixed) {
  const SystemStructure& s = evaluator.structure();
  double floor = 0.0;
  for (int a = 0; a < s.num_vertices(); ++a) {
    if (IsFixed(fixed, a)) continue;
    double row[3] = {0, 0, 0};
    for (int k = s.row_start(a); k < s.row_start(a + 1); ++k) {
      const double* block = evaluator.block(k);
      const double* yb = y + 3 * s.block_col(k);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) row[r] += std::abs(block[3 * r + c]) * std::abs(yb[c]);
    }
    floor = std::max({floor, row[0], row[1], row[2]});
  }
  return 2.0 * std::numeric_limits<double>::epsilon() * floor;
}

// With ExtrapolationOptions::reuse_factorization: a new Jacobian and LU cost about as
// much as this many iterations with the old LU (one values-only evaluation and one
// solve; on the faces 0.43 s against 0.02 s). The next iteration refactorizes only if
// the chord steps, at their last contraction rate, would need more than that (plus
// the ~3 iterations after a refresh) to reach the tolerance, if a step contracted by
// less than kStaleContraction, or if it needed the line search.
constexpr double kRefreshCost = 20.0;
constexpr double kStaleContraction = 0.9;

bool RefreshFactorization(double previous_residual, double residual, double tolerance, double alpha) {
  if (alpha < 1.0) return true;
  const double contraction = residual / previous_residual;
  if (!(contraction < kStaleContraction)) return true;
  if (contraction <= 0.0) return false;
  const double remaining = std::log(tolerance / residual) / std::log(contraction);
  return remaining > kRefreshCost + 3.0;
}

void SolveNewtonLu(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                   const VertexDofs& dofs, const ExtrapolationOptions& options, SystemEvaluator* evaluator,
                   Positions* y, ExtrapolationReport* report) {
  // Equations P^T F: the same DOFs as the unknowns (a structurally symmetric reduced
  // Jacobian, which UMFPACK factorizes with a symmetric ordering). That is equivalent
  // to F = 0 unless the gauge triangle of the predictor is rotated by ~90 degrees
  // against s_k's; then the gauge chosen on s_k serves as equations instead.
  const bool symmetric = GaugeEquivalence(topology, current, fixed, dofs) > 1e-6;
  const VertexDofs equations = symmetric ? dofs : ChooseVertexDofs(topology, current, fixed);
  if (equations.num_dofs != dofs.num_dofs)
    throw Error("extrapolation: internal error: gauge of s_k and of the predictor differ in size");
  ReducedJacobian jacobian(evaluator->structure(), equations, dofs);
  UmfpackLu lu;
  const int first_iteration = report->iterations;  // after a quasi-Newton attempt
  constexpr double kArmijo = 1e-4;
  constexpr int kMaxHalvings = 20;  // alpha >= 2^-20 ~ 1e-6
  double merit = Merit(evaluator->residual(), fixed);
  bool refresh = true;  // evaluate the Jacobian and factorize it in this iteration
  Positions trial;
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    if (refresh) {
      if (!evaluator->Evaluate(y->data(), true)) {
        report->termination = Termination::kDegenerate;
        report->message = "evaluation failed at an accepted iterate";
        return;
      }
      if (iteration == 1) {
        report->rounding_floor = RoundingFloor(*evaluator, y->data(), fixed);
        report->tolerance = std::max(report->tolerance, report->rounding_floor);
        if (report->residual <= report->tolerance) {
          report->converged = true;
          report->termination = Termination::kConverged;
          report->message = "converged (at the predictor)";
          return;
        }
      }
    }
    const auto linear_start = Clock::now();
    bool solved = true;
    if (refresh) {
      jacobian.Assemble(*evaluator);
      solved = lu.Factorize(jacobian.size(), jacobian.ap(), jacobian.ai(), jacobian.ax());
      ++report->factorizations;
    }
    Eigen::VectorXd dz;
    solved = solved && lu.Solve(jacobian.ap(), jacobian.ai(), jacobian.ax(),
                                jacobian.NegativeReducedResidual(evaluator->residual()), &dz) &&
             dz.allFinite();
    report->linear_solver_seconds += SecondsSince(linear_start);
    report->iterations = first_iteration + iteration;
    if (!solved) {
      report->termination = Termination::kSingular;
      report->message = "the reduced Jacobian is singular (UMFPACK rcond " + Format("%.3g", lu.rcond()) + ")";
      return;
    }
    // Armijo backtracking on 1/2 |F|^2 (the Newton step is a descent direction with
    // directional derivative -|F|^2); degenerate trial shapes count as failures.
    double alpha = 1.0;
    bool accepted = false;
    for (int halving = 0; halving <= kMaxHalvings; ++halving, alpha *= 0.5) {
      trial = *y;
      ApplyStep(dofs, dz, alpha, &trial);
      if (evaluator->Evaluate(trial.data(), false)) {
        const double trial_merit = Merit(evaluator->residual(), fixed);
        if (trial_merit <= (1.0 - 2.0 * kArmijo * alpha) * merit) {
          accepted = true;
          merit = trial_merit;
          break;
        }
      }
      ++report->line_search_backtracks;
    }
    if (!accepted) {
      if (!refresh) {
        refresh = true;  // a stale factorization's step: retry from y with a fresh Jacobian
        continue;
      }
      report->termination = Termination::kLineSearchFailed;
      report->message = "line search failed at residual " + Format("%.3g", report->residual) +
                        " (tolerance " + Format("%.3g", report->tolerance) + ")";
      return;
    }
    y->swap(trial);
    const double previous_residual = report->residual;
    report->residual = ResidualNorm(evaluator->residual(), fixed);
    report->residual_history.push_back(report->residual);
    if (report->residual <= report->tolerance) {
      report->converged = true;
      report->termination = Termination::kConverged;
      report->message = "converged";
      return;
    }
    refresh = !options.reuse_factorization ||
              RefreshFactorization(previous_residual, report->residual, report->tolerance, alpha);
  }
  report->termination = Termination::kMaxIterations;
  report->message = "reached max_iterations";
}

// ---------------------------------------------------------------------------------
// Quasi-Newton: Anderson-accelerated iteration on the metric at s_k.

// At s_{k+1} = s_k the mixed Hessian is minus the Hessian of W[s_k, .] there (d1 W and
// d2 W vanish on the diagonal s~ = s, so d1 d2 W = -d2 d2 W): M(s_k) = -G_k with G_k
// the metric at s_k, symmetric positive definite once the gauge is removed. The
// iteration z <- z + g(z), g = (P^T G_k P)^{-1} P^T F (the chord step of the linear
// model M ~ -G_k), is accelerated by Anderson mixing over the last kAndersonDepth
// steps (type II: z <- z + g - (dZ + dG) gamma, gamma minimizing |g - dG gamma|).
// One Jacobian (at s_k, not at the unknown), one sparse Cholesky (CHOLMOD
// supernodal, half an LU's flops and far faster), then one values-only evaluation and
// one pair of triangular solves per iteration. Measured on the faces (7118 vertices):
// 15 iterations to the rounding floor, against 4 Newton iterations with 4 LU
// factorizations, or 18 chord iterations on the LU of M at the predictor.
constexpr int kAndersonDepth = 5;
// Give up (and let Newton finish from the best iterate) after this many iterations
// without improving the best residual by kAndersonProgress, or on divergence.
constexpr int kAndersonPatience = 4;
constexpr double kAndersonProgress = 0.9;
constexpr double kAndersonDivergence = 1e3;

// A CHOLMOD view (no copy) of a sorted, packed compressed-column matrix: n x n, column
// pointers p (n + 1), row indices i, values x (nullptr: a pattern), stype as CHOLMOD's
// (1: the upper triangle is read, -1: the lower one).
cholmod_sparse CholmodView(int n, const std::vector<int>& p, const std::vector<int>& i, const double* x, int stype) {
  cholmod_sparse a{};
  a.nrow = a.ncol = n;
  a.nzmax = std::max<std::size_t>(1, i.size());
  a.p = const_cast<int*>(p.data());
  a.i = const_cast<int*>(i.data());
  a.x = const_cast<double*>(x);
  a.stype = stype;
  a.itype = CHOLMOD_INT;
  a.xtype = x != nullptr ? CHOLMOD_REAL : CHOLMOD_PATTERN;
  a.dtype = CHOLMOD_DOUBLE;
  a.sorted = 1;
  a.packed = 1;
  return a;
}

// A fill-reducing order of the vertices with DOFs (their indices, first pivot first),
// computed on the vertex graph (the block pattern of M, 9x smaller than the scalar
// one): CHOLMOD's AMD, METIS or constrained nested dissection on that graph, each
// vertex's DOFs then kept together. On the faces METIS needs ~17% fewer factorization
// flops than AMD on the scalar pattern.
std::vector<int> FillReducingVertexOrder(const SystemStructure& structure, const VertexDofs& dofs,
                                         FillOrdering ordering, cholmod_common* common) {
  const int m = structure.num_vertices();
  std::vector<int> vertex(m, -1), original;  // compact index of vertices with DOFs
  for (int v = 0; v < m; ++v)
    if (dofs.dims[v] > 0) vertex[v] = static_cast<int>(original.size()), original.push_back(v);
  const int n = static_cast<int>(original.size());
  std::vector<int> p(n + 1, 0), i;
  i.reserve(structure.num_blocks());
  for (int c = 0; c < n; ++c) {
    const int v = original[c];
    for (int k = structure.row_start(v); k < structure.row_start(v + 1); ++k) {
      const int u = vertex[structure.block_col(k)];
      if (u >= 0 && u != c) i.push_back(u);
    }
    p[c + 1] = static_cast<int>(i.size());
  }
  i.reserve(1);  // (a view of an empty graph still points at storage)
  // Symmetric, both triangles stored: CHOLMOD reads the upper one.
  cholmod_sparse graph = CholmodView(n, p, i, nullptr, 1);
  std::vector<int> order(n);
  bool ok = false;
  if (ordering == FillOrdering::kAmd) {
    ok = cholmod_amd(&graph, nullptr, 0, order.data(), common) != 0;
  } else if (ordering == FillOrdering::kNestedDissection) {
    std::vector<int> cparent(n), cmember(n);
    ok = cholmod_nested_dissection(&graph, nullptr, 0, order.data(), cparent.data(), cmember.data(), common) >= 0;
  } else {
    ok = cholmod_metis(&graph, nullptr, 0, 0, order.data(), common) != 0;
  }
  if (!ok) std::iota(order.begin(), order.end(), 0);
  for (int& c : order) c = original[c];
  return order;
}

// `order` (vertices) rearranged into a postorder of the elimination tree of the vertex
// graph in that order. Each vertex's DOFs form a dense diagonal block, so the scalar
// elimination tree is the vertex tree with every vertex a chain: the expanded order is
// postordered too, as CHOLMOD's supernodal analysis needs (it would otherwise postorder
// itself and permute the matrix on every factorization).
std::vector<int> Postordered(const SystemStructure& structure, const std::vector<int>& order,
                             cholmod_common* common) {
  const int n = static_cast<int>(order.size());
  std::vector<int> position(structure.num_vertices(), -1);
  for (int k = 0; k < n; ++k) position[order[k]] = k;
  // The upper triangle in the new order: column k lists the rows j < k, ascending.
  std::vector<int> p(n + 1, 0), i;
  i.reserve(structure.num_blocks() / 2);
  for (int k = 0; k < n; ++k) {
    const int v = order[k];
    const std::size_t first = i.size();
    for (int b = structure.row_start(v); b < structure.row_start(v + 1); ++b) {
      const int j = position[structure.block_col(b)];
      if (j >= 0 && j < k) i.push_back(j);
    }
    std::sort(i.begin() + first, i.end());
    p[k + 1] = static_cast<int>(i.size());
  }
  i.reserve(1);
  cholmod_sparse upper = CholmodView(n, p, i, nullptr, 1);
  std::vector<int> parent(n), post(n);
  if (n == 0 || !cholmod_etree(&upper, parent.data(), common) ||
      cholmod_postorder(parent.data(), n, nullptr, post.data(), common) != n)
    return order;
  std::vector<int> result(n);
  for (int k = 0; k < n; ++k) result[k] = order[post[k]];
  return result;
}

// Asks the kernel to back [data, data + bytes) with transparent huge pages where it
// allows them (Linux: THP "madvise" mode). For large buffers filled once and then read
// (the Cholesky factor, 34 MB on the faces): a fault per 2 MB instead of per 4 kB page.
// Only the 2 MB-aligned interior is advised; a no-op elsewhere.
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

// The CHOLMOD supernodal Cholesky of P^T G_k P (G_k = -M(s_k, s_k), from the
// evaluator's blocks), its ordering and symbolic analysis kept over the steps of a shot
// path while the DOF pattern (gauge vertices, fixed vertices) stays the same.
// The matrix is assembled straight into the factor's order (a postordered fill-reducing
// vertex order, see Postordered), lower triangle only, which CHOLMOD factorizes as it
// stands: no permuted transposes of the matrix at the analysis or per factorization.
// Right-hand sides and solutions are in the DOF order of `dofs`.
class MetricFactorization {
 public:
  explicit MetricFactorization(FillOrdering ordering = FillOrdering::kAutomatic) : ordering_(ordering) {
    cholmod_start(&common_);
    common_.print = 0;  // failures are handled
    common_.error_handler = nullptr;
    common_.supernodal = CHOLMOD_SUPERNODAL;
    common_.final_asis = 1;
    common_.nmethods = 1;
    common_.method[0].ordering = CHOLMOD_NATURAL;  // the matrix comes in its order
    common_.postorder = 0;                         // and postordered
  }
  MetricFactorization(const MetricFactorization&) = delete;
  MetricFactorization& operator=(const MetricFactorization&) = delete;
  ~MetricFactorization() {
    solver_.reset();
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    cholmod_finish(&common_);
  }

  bool Factorize(const SystemStructure& structure, const VertexDofs& dofs, const SystemEvaluator& evaluator) {
    internal::SerialOpenMp serial_openmp;
    if (factor_ == nullptr || dims_ != dofs.dims) {
      solver_.reset();
      if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
      BuildPattern(structure, dofs);
      cholmod_sparse a = Matrix();
      factor_ = cholmod_analyze(&a, &common_);
      if (factor_ == nullptr) return false;
      // The numeric factor allocated now (CHOLMOD leaves it uninitialized) and advised
      // huge pages before the factorization first writes it.
      if (!cholmod_change_factor(CHOLMOD_REAL, 1, 1, 1, 1, factor_, &common_)) return false;
      AdviseHugePages(factor_->x, factor_->xsize * sizeof(double));
      dims_ = dofs.dims;
    }
    AssembleValues(dofs, evaluator);
    cholmod_sparse a = Matrix();
    const bool ok = cholmod_factorize(&a, factor_, &common_) != 0 && common_.status == CHOLMOD_OK &&
                    factor_->minor == factor_->n;
    if (ok && solver_ == nullptr)
      solver_ = std::make_unique<internal::SupernodalSolver>(factor_, evaluator.num_threads());
    return ok;
  }

  // (P^T G_k P)^{-1} b, by the triangular solves of src/linalg/supernodal_solve.h (the
  // elimination tree's subtrees on the evaluator's threads; bitwise the same result
  // for any number of threads). On the faces (34.7 MB factor) 15 solves on 2 threads
  // took 0.51 to 0.59 of the time of 15 cholmod_solve2.
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) {
    const int n = static_cast<int>(perm_.size());
    for (int k = 0; k < n; ++k) permuted_[k] = b[perm_[k]];
    solver_->Solve(permuted_.data(), permuted_.data());
    Eigen::VectorXd x(n);
    for (int k = 0; k < n; ++k) x[perm_[k]] = permuted_[k];
    return x;
  }

 private:
  // The lower triangle's pattern in the factor's order. Column j of vertex v (its
  // DOFs d >= j first, then the vertices after v adjacent to it, in order) takes its
  // values from the blocks listed for v: entry_block_ (the structure's block (u, v)),
  // entry_vertex_ (u) and entry_row_ (the offset of u's first row below the diagonal
  // block).
  void BuildPattern(const SystemStructure& structure, const VertexDofs& dofs) {
    const std::vector<int> order =
        Postordered(structure, FillReducingVertexOrder(structure, dofs, ordering_, &common_), &common_);
    const int m = structure.num_vertices();
    std::vector<int> position(m, -1);
    for (int k = 0; k < static_cast<int>(order.size()); ++k) position[order[k]] = k;
    order_ = order;
    first_dof_.assign(m, -1);
    perm_.clear();
    for (int v : order) {
      first_dof_[v] = static_cast<int>(perm_.size());
      for (int d = 0; d < dofs.dims[v]; ++d) perm_.push_back(dofs.offset[v] + d);
    }
    permuted_.resize(perm_.size());
    entry_start_.assign(order.size() + 1, 0);
    entry_block_.clear();
    entry_vertex_.clear();
    entry_row_.clear();
    std::vector<std::pair<int, int>> below;  // (position, block)
    for (int k = 0; k < static_cast<int>(order.size()); ++k) {
      const int v = order[k];
      below.clear();
      int diagonal = -1;
      for (int b = structure.row_start(v); b < structure.row_start(v + 1); ++b) {
        const int u = structure.block_col(b);
        if (u == v) diagonal = structure.BlockIndex(v, v);
        if (position[u] > k) below.push_back({position[u], structure.BlockIndex(u, v)});
      }
      std::sort(below.begin(), below.end());
      entry_block_.push_back(diagonal);
      entry_vertex_.push_back(v);
      entry_row_.push_back(0);
      int row = 0;
      for (const auto& [pos, block] : below) {
        entry_block_.push_back(block);
        entry_vertex_.push_back(order[pos]);
        entry_row_.push_back(row);
        row += dofs.dims[order[pos]];
      }
      entry_start_[k + 1] = static_cast<int>(entry_block_.size());
    }
    // Column pointers and row indices.
    lp_.assign(perm_.size() + 1, 0);
    li_.clear();
    for (int k = 0; k < static_cast<int>(order.size()); ++k) {
      const int v = order[k];
      for (int j = 0; j < dofs.dims[v]; ++j) {
        for (int d = j; d < dofs.dims[v]; ++d) li_.push_back(first_dof_[v] + d);
        for (int e = entry_start_[k] + 1; e < entry_start_[k + 1]; ++e)
          for (int d = 0; d < dofs.dims[entry_vertex_[e]]; ++d) li_.push_back(first_dof_[entry_vertex_[e]] + d);
        lp_[first_dof_[v] + j + 1] = static_cast<int>(li_.size());
      }
    }
    lx_.assign(li_.size(), 0.0);
  }

  // lx_ = the lower triangle of P^T G_k P = -P^T M P, columns in parallel.
  void AssembleValues(const VertexDofs& dofs, const SystemEvaluator& evaluator) {
    using Block = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;
    ParallelFor(evaluator.num_threads(), static_cast<int>(order_.size()), [&](int, int begin, int end) {
      for (int k = begin; k < end; ++k) {
        const int v = order_[k], dv = dofs.dims[v];
        const Eigen::Matrix3d& pv = dofs.basis[v];
        for (int e = entry_start_[k]; e < entry_start_[k + 1]; ++e) {
          const int u = entry_vertex_[e], du = dofs.dims[u];
          // Block (u, v) of -M, reduced: rows u's DOFs, columns v's.
          const Eigen::Matrix3d reduced = -(dofs.basis[u].transpose() * Block(evaluator.block(entry_block_[e])) * pv);
          for (int j = 0; j < dv; ++j) {
            double* column = lx_.data() + lp_[first_dof_[v] + j];
            if (e == entry_start_[k]) {
              for (int d = j; d < dv; ++d) column[d - j] = reduced(d, j);
            } else {
              double* rows = column + (dv - j) + entry_row_[e];
              for (int d = 0; d < du; ++d) rows[d] = reduced(d, j);
            }
          }
        }
      }
    });
  }

  cholmod_sparse Matrix() { return CholmodView(static_cast<int>(perm_.size()), lp_, li_, lx_.data(), -1); }

  FillOrdering ordering_;
  cholmod_common common_;
  cholmod_factor* factor_ = nullptr;
  std::unique_ptr<internal::SupernodalSolver> solver_;  // for factor_'s analysis
  std::vector<int> dims_;
  std::vector<int> order_, first_dof_, perm_;  // vertices in pivot order; DOF k's index in dofs
  std::vector<int> entry_start_, entry_block_, entry_vertex_, entry_row_;
  std::vector<int> lp_, li_;
  std::vector<double> lx_, permuted_;
};

// Returns true if it converged; otherwise y is its best iterate and Newton takes over.
bool SolveMetricAnderson(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                         const VertexDofs& dofs, const ExtrapolationOptions& options, SystemEvaluator* evaluator,
                         MetricFactorization* cholesky, Positions* y, ExtrapolationReport* report) {
  // P^T G_k P is symmetric only with the same DOFs as equations and unknowns.
  if (GaugeEquivalence(topology, current, fixed, dofs) <= 1e-6) {
    report->termination = Termination::kGaugeRotated;
    report->message = "gauge of the predictor rotated against s_k's";
    return false;
  }
  if (!evaluator->EvaluateJacobianAtRest(current)) {
    report->termination = Termination::kDegenerate;
    report->message = "the metric at s_k is not finite";
    return false;
  }
  report->rounding_floor = RoundingFloor(*evaluator, y->data(), fixed);
  report->tolerance = std::max(report->tolerance, report->rounding_floor);
  const auto factor_start = Clock::now();
  const int n = dofs.num_dofs;
  const bool factorized = cholesky->Factorize(evaluator->structure(), dofs, *evaluator);
  ++report->factorizations;
  report->linear_solver_seconds += SecondsSince(factor_start);
  if (!factorized) {
    report->termination = Termination::kSingular;
    report->message = "the metric at s_k is not positive definite";
    return false;
  }
  // The evaluator still holds F at the predictor (EvaluateJacobianAtRest leaves it).
  std::deque<Eigen::VectorXd> step_history, g_history;
  Eigen::VectorXd previous_g;
  Positions best = *y, trial;
  double best_residual = report->residual;
  int stalled = 0;
  for (int iteration = 1; iteration <= options.max_quasi_newton_iterations; ++iteration) {
    const auto linear_start = Clock::now();
    // The chord step of M ~ -G_k (M g = -F): g = -(P^T G_k P)^{-1} (-P^T F).
    const Eigen::VectorXd g = -cholesky->Solve(NegativeReducedResidual(dofs, evaluator->residual()));
    Eigen::VectorXd dz = g;
    if (previous_g.size() > 0) {
      g_history.push_back(g - previous_g);
      while (static_cast<int>(g_history.size()) > kAndersonDepth) {
        g_history.pop_front();
        step_history.pop_front();
      }
      Eigen::MatrixXd dg(n, g_history.size()), dzs(n, g_history.size());
      for (std::size_t i = 0; i < g_history.size(); ++i) {
        dg.col(i) = g_history[i];
        dzs.col(i) = step_history[i];
      }
      const Eigen::VectorXd gamma = dg.colPivHouseholderQr().solve(g);
      if (gamma.allFinite()) dz = g - (dzs + dg) * gamma;
    }
    report->linear_solver_seconds += SecondsSince(linear_start);
    report->iterations = iteration;
    if (!dz.allFinite()) {
      report->termination = Termination::kSingular;
      report->message = "non-finite quasi-Newton step";
      break;
    }
    // A step onto a degenerate triangle (the membrane barrier) is halved; the history
    // restarts from the shortened step.
    constexpr int kMaxHalvings = 10;
    double alpha = 1.0;
    bool finite = false;
    for (int halving = 0;; ++halving) {
      trial = *y;
      ApplyStep(dofs, dz, alpha, &trial);
      finite = evaluator->Evaluate(trial.data(), false);
      if (finite || halving == kMaxHalvings) break;
      ++report->line_search_backtracks;
      alpha *= 0.5;
    }
    if (!finite) {
      report->termination = Termination::kDegenerate;
      report->message = "every shortened quasi-Newton step is degenerate";
      break;
    }
    if (alpha < 1.0) {
      g_history.clear();
      step_history.clear();
      previous_g.resize(0);
    } else {
      previous_g = g;
      step_history.push_back(dz);
    }
    y->swap(trial);
    report->residual = ResidualNorm(evaluator->residual(), fixed);
    report->residual_history.push_back(report->residual);
    if (report->residual <= report->tolerance) {
      report->converged = true;
      report->termination = Termination::kConverged;
      report->message = "converged";
      return true;
    }
    if (report->residual < kAndersonProgress * best_residual) {
      best = *y;
      best_residual = report->residual;
      stalled = 0;
    } else if (++stalled >= kAndersonPatience || report->residual > kAndersonDivergence * best_residual) {
      report->termination = Termination::kStalled;
      report->message = "quasi-Newton stalled at residual " + Format("%.3g", best_residual);
      break;
    }
  }
  if (report->residual > best_residual) {
    *y = best;
    report->residual = best_residual;
    evaluator->Evaluate(y->data(), false);
  }
  if (report->message.empty()) {
    report->termination = Termination::kMaxIterations;
    report->message = "quasi-Newton reached its iteration limit";
  }
  return false;
}

// ---------------------------------------------------------------------------------
// The canonical formulation: Ceres least squares over per-vertex residual blocks.

// Evaluates all elements once per point for the per-vertex cost functions.
class ElementCallback : public ceres::EvaluationCallback {
 public:
  ElementCallback(SystemEvaluator* evaluator, const double* y, int size)
      : evaluator_(evaluator), y_(y), point_(size) {}

  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override {
    if (new_evaluation_point) have_values_ = have_jacobians_ = false;
    if (have_values_ && (have_jacobians_ || !evaluate_jacobians)) return;
    ok_ = evaluator_->Evaluate(y_, evaluate_jacobians);
    have_values_ = true;
    have_jacobians_ = evaluate_jacobians;
    std::copy(y_, y_ + point_.size(), point_.begin());
  }

  bool ok() const { return ok_; }
  // True if the cached values belong to the positions now in y.
  bool AtCurrentPoint() const { return have_values_ && ok_ && std::equal(point_.begin(), point_.end(), y_); }
  const SystemEvaluator& evaluator() const { return *evaluator_; }

 private:
  SystemEvaluator* evaluator_;
  const double* y_;
  std::vector<double> point_;
  bool have_values_ = false, have_jacobians_ = false, ok_ = false;
};

// F's 3 components at one vertex, over the blocks of the vertices it couples to.
class VertexResidual : public ceres::CostFunction {
 public:
  VertexResidual(const ElementCallback* callback, int vertex) : callback_(callback), vertex_(vertex) {
    const SystemStructure& s = callback->evaluator().structure();
    set_num_residuals(3);
    for (int k = s.row_start(vertex); k < s.row_start(vertex + 1); ++k) mutable_parameter_block_sizes()->push_back(3);
  }

  bool Evaluate(double const* const*, double* residuals, double** jacobians) const override {
    if (!callback_->ok()) return false;
    const SystemEvaluator& evaluator = callback_->evaluator();
    const Eigen::VectorXd& f = evaluator.residual();
    for (int c = 0; c < 3; ++c) residuals[c] = f[3 * vertex_ + c];
    if (jacobians != nullptr) {
      const int first = evaluator.structure().row_start(vertex_);
      for (std::size_t j = 0; j < parameter_block_sizes().size(); ++j)
        if (jacobians[j] != nullptr) std::copy_n(evaluator.block(first + static_cast<int>(j)), 9, jacobians[j]);
    }
    return true;
  }

 private:
  const ElementCallback* callback_;
  int vertex_;
};

// Stops Ceres when |F|_inf reaches the tolerance; records the residual history.
class ResidualCallback : public ceres::IterationCallback {
 public:
  ResidualCallback(const ElementCallback* elements, SystemEvaluator* evaluator, const double* y,
                   const std::vector<bool>& fixed, ExtrapolationReport* report)
      : elements_(elements), evaluator_(evaluator), y_(y), fixed_(fixed), report_(report) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (!have_floor_ && evaluator_->has_jacobian()) {
      // Ceres has evaluated the Jacobian (at the predictor, before iteration 0's call).
      have_floor_ = true;
      report_->rounding_floor = RoundingFloor(*evaluator_, y_, fixed_);
      report_->tolerance = std::max(report_->tolerance, report_->rounding_floor);
    }
    if (summary.iteration == 0)
      return report_->residual <= report_->tolerance ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
    if (!summary.step_is_successful) {
      ++report_->line_search_backtracks;
      return ceres::SOLVER_CONTINUE;
    }
    if (!elements_->AtCurrentPoint()) evaluator_->Evaluate(y_, false);
    report_->residual = ResidualNorm(evaluator_->residual(), fixed_);
    report_->residual_history.push_back(report_->residual);
    return report_->residual <= report_->tolerance ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  const ElementCallback* elements_;
  SystemEvaluator* evaluator_;
  const double* y_;
  const std::vector<bool>& fixed_;
  ExtrapolationReport* report_;
  bool have_floor_ = false;
};

void SolveCeres(const std::vector<bool>& fixed, const VertexDofs& dofs, const ExtrapolationOptions& options,
                SystemEvaluator* evaluator, Positions* y, ExtrapolationReport* report) {
  const SystemStructure& structure = evaluator->structure();
  ElementCallback elements(evaluator, y->data(), static_cast<int>(y->size()));
  ceres::Problem::Options problem_options;
  problem_options.evaluation_callback = &elements;
  ceres::Problem problem(problem_options);
  for (int v = 0; v < structure.num_vertices(); ++v) {
    if (IsFixed(fixed, v)) continue;
    std::vector<double*> blocks;
    for (int k = structure.row_start(v); k < structure.row_start(v + 1); ++k)
      blocks.push_back(y->data() + 3 * structure.block_col(k));
    problem.AddResidualBlock(new VertexResidual(&elements, v), nullptr, blocks);
  }
  ApplyVertexDofs(dofs, y->data(), &problem);

  ResidualCallback residual_callback(&elements, evaluator, y->data(), fixed, report);
  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // A huge trust region makes the LM step the Gauss-Newton step (damping 1e-16 of
  // the diagonal); it shrinks only after a failed step (e.g. a degenerate triangle).
  solver_options.initial_trust_region_radius = 1e16;
  solver_options.max_trust_region_radius = 1e16;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver_options.num_threads = evaluator->num_threads();
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = 0.0;
  solver_options.gradient_tolerance = 0.0;
  solver_options.parameter_tolerance = 0.0;
  solver_options.update_state_every_iteration = true;
  solver_options.callbacks.push_back(&residual_callback);
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  internal::SolveCeres(solver_options, &problem, &summary);
  report->iterations = static_cast<int>(summary.iterations.size()) - 1;
  report->linear_solver_seconds = summary.linear_solver_time_in_seconds;
  // Ceres leaves its best (last accepted) point in y.
  if (!elements.AtCurrentPoint()) evaluator->Evaluate(y->data(), false);
  report->residual = ResidualNorm(evaluator->residual(), fixed);
  report->converged = report->residual <= report->tolerance;
  report->termination = report->converged ? Termination::kConverged : internal::CeresTermination(summary);
  report->message = report->converged ? "converged" : "ceres: " + summary.message;
}

// One step with a prepared structure (shared by shooting).
Positions Step(const Topology& topology, const SystemStructure& structure, MetricFactorization* cholesky,
               const Positions& previous, const Positions& current, const Material& material,
               const ExtrapolationOptions& options, ExtrapolationReport* report) {
  const auto start = Clock::now();
  *report = ExtrapolationReport();
  SystemEvaluator evaluator(&structure, material, options.num_threads);
  evaluator.SetStep(previous, current);

  // Predictor s_k + beta (s_k - s_{k-1}), fixed vertices where fixed_motion puts them
  // (s_k or 2 s_k - s_{k-1}, whatever beta); beta halved while F is not finite there
  // (a degenerate triangle).
  constexpr int kMaxPredictorHalvings = 20;
  Positions y;
  double beta = 1.0;
  for (int halving = 0;; ++halving, beta *= 0.5) {
    if (halving > kMaxPredictorHalvings) beta = 0.0;
    y = current + beta * (current - previous);
    for (int v = 0; v < topology.num_vertices; ++v)
      if (IsFixed(options.fixed, v)) {
        y.row(v) = current.row(v);
        if (options.fixed_motion == FixedMotion::kLinear) y.row(v) += current.row(v) - previous.row(v);
      }
    if (evaluator.Evaluate(y.data(), false)) break;
    if (beta == 0.0) throw Error("extrapolation: F is not finite at s_k");
  }
  report->predictor_scale = beta;
  report->initial_residual = report->residual = ResidualNorm(evaluator.residual(), options.fixed);
  report->residual_history.push_back(report->residual);
  report->tolerance = std::max(options.relative_tolerance * report->initial_residual, options.absolute_tolerance);
  const VertexDofs dofs = ChooseVertexDofs(topology, y, options.fixed);
  if (report->residual <= report->tolerance) {
    report->converged = true;
    report->termination = Termination::kConverged;
    report->message = "converged (at the predictor)";
  } else if (options.solver == ExtrapolationSolver::kQuasiNewton) {
    if (!SolveMetricAnderson(topology, current, options.fixed, dofs, options, &evaluator, cholesky, &y, report)) {
      report->fallback = report->message;
      report->message.clear();
      SolveNewtonLu(topology, current, options.fixed, dofs, options, &evaluator, &y, report);
    }
  } else if (options.solver == ExtrapolationSolver::kNewtonLU) {
    SolveNewtonLu(topology, current, options.fixed, dofs, options, &evaluator, &y, report);
  } else {
    SolveCeres(options.fixed, dofs, options, &evaluator, &y, report);
  }
  // Converged above the requested tolerance: within the rounding floor that raised it.
  if (report->converged &&
      report->residual > std::max(options.relative_tolerance * report->initial_residual, options.absolute_tolerance))
    report->termination = Termination::kRoundingFloor;
  report->evaluation_seconds = evaluator.seconds();
  report->seconds = SecondsSince(start);
  return y;
}

}  // namespace

namespace {
// `options`, once the material and the options are checked (throws Error).
const ExtrapolationOptions& Checked(const Topology& topology, const Material& material,
                                    const ExtrapolationOptions& options) {
  material.Validate();
  CheckOptions(topology, options);
  return options;
}
}  // namespace

struct Extrapolator::Impl {
  Impl(const Topology& topology, const Material& material, const ExtrapolationOptions& options)
      : topology(topology),
        material(material),
        options(Checked(topology, material, options)),
        model(ActiveModelOf(topology, material, options.fixed)),
        structure(topology, model),
        cholesky(options.ordering == FillOrdering::kAutomatic ? FillOrdering::kMetis : options.ordering) {}
  const Topology& topology;
  Material material;
  ExtrapolationOptions options;
  internal::ActiveModel model;
  SystemStructure structure;
  MetricFactorization cholesky;
};

Extrapolator::Extrapolator(const Topology& topology, const Material& material, const ExtrapolationOptions& options)
    : impl_(std::make_unique<Impl>(topology, material, options)) {}

Extrapolator::~Extrapolator() = default;

const ExtrapolationOptions& Extrapolator::options() const { return impl_->options; }

ModelSize Extrapolator::modelled() const {
  const internal::ActiveModel& model = impl_->model;
  return {3LL * model.num_free_vertices, model.num_referenced_vertices, static_cast<long long>(model.faces.size()),
          static_cast<long long>(model.hinges.size())};
}

ModelSize Extrapolator::full() const {
  const Topology& topology = impl_->topology;
  return {3LL * topology.num_vertices, topology.num_vertices, topology.num_faces(),
          impl_->material.bending_weight > 0.0 ? static_cast<long long>(topology.hinges.size()) : 0};
}

Positions Extrapolator::Step(const Positions& previous, const Positions& current, ExtrapolationReport* report) {
  CheckShape(impl_->topology, previous, "s_{k-1}");
  CheckShape(impl_->topology, current, "s_k");
  ExtrapolationReport local;
  internal::SerialBlas serial_blas(impl_->options.num_threads);
  return shellspace::Step(impl_->topology, impl_->structure, &impl_->cholesky, previous, current, impl_->material,
                          impl_->options, report ? report : &local);
}

Positions ExtrapolateStep(const Topology& topology, const Positions& previous, const Positions& current,
                          const Material& material, const ExtrapolationOptions& options,
                          ExtrapolationReport* report) {
  // One step: the ordering is computed for one factorization; AMD's is the cheapest.
  ExtrapolationOptions single = options;
  if (single.ordering == FillOrdering::kAutomatic) single.ordering = FillOrdering::kAmd;
  Extrapolator extrapolator(topology, material, single);
  return extrapolator.Step(previous, current, report);
}

Path Shoot(const Topology& topology, const Positions& s0, const Positions& s1, int num_steps,
           const Material& material, const ExtrapolationOptions& options, ShootingReport* report) {
  const auto start = Clock::now();
  material.Validate();
  CheckShape(topology, s0, "s_0");
  CheckShape(topology, s1, "s_1");
  CheckOptions(topology, options);
  if (num_steps < 1) throw Error("extrapolation: the number of steps must be >= 1, got " + std::to_string(num_steps));
  ShootingReport local;
  ShootingReport& out = report ? *report : local;
  out = ShootingReport();
  out.initial_energy = ElasticEnergy(topology, s0, s1, material);
  if (!std::isfinite(out.initial_energy.total))
    throw Error("extrapolation: W[s_0, s_1] is not finite (degenerate triangle in s_1)");
  // Its ordering and analysis serve every step: METIS's fewer flops pay for its cost.
  Extrapolator extrapolator(topology, material, options);
  out.modelled = extrapolator.modelled();
  out.full = extrapolator.full();
  Path path = {s0, s1};
  out.converged = true;
  out.message = "converged";
  for (int step = 1; step <= num_steps; ++step) {
    ShootingStep record;
    record.shape = step + 1;
    Positions next = extrapolator.Step(path[step - 1], path[step], &record.solve);
    record.energy = ElasticEnergy(topology, path[step], next, material);
    out.steps.push_back(record);
    if (options.progress) {
      char line[256];
      std::snprintf(line, sizeof(line),
                    "step %d/%d: s_%d  W membrane %.6g bending %.6g  iterations %d  residual %.3g  %.3f s%s", step,
                    num_steps, step + 1, record.energy.membrane, record.energy.bending, record.solve.iterations,
                    record.solve.residual, record.solve.seconds, record.solve.converged ? "" : "  NOT CONVERGED");
      options.progress(line);
    }
    if (!record.solve.converged) {
      out.converged = false;
      out.termination = record.solve.termination;
      out.message = "step " + std::to_string(step) + " (s_" + std::to_string(step + 1) +
                    ") did not converge: " + record.solve.message;
      break;
    }
    path.push_back(std::move(next));
  }
  out.seconds = SecondsSince(start);
  return path;
}

Path Exponential(const Topology& topology, const Positions& s0, const Positions& velocity, int num_steps,
                 const Material& material, const ExtrapolationOptions& options, ShootingReport* report) {
  CheckShape(topology, s0, "s_0");
  CheckShape(topology, velocity, "the velocity");
  if (num_steps < 1) throw Error("extrapolation: the number of steps must be >= 1, got " + std::to_string(num_steps));
  const Positions s1 = s0 + velocity / static_cast<double>(num_steps);
  if (num_steps > 1) return Shoot(topology, s0, s1, num_steps - 1, material, options, report);
  material.Validate();
  if (report) {
    *report = ShootingReport();
    report->initial_energy = ElasticEnergy(topology, s0, s1, material);
    report->converged = true;
    report->message = "converged (no extrapolation step for K = 1)";
  }
  return {s0, s1};
}

Positions Logarithm(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                    const Material& material, const InterpolationOptions& options, InterpolationReport* report,
                    Path* path) {
  CheckShape(topology, a, "s_A");
  CheckShape(topology, b, "s_B");
  if (num_steps < 1) throw Error("logarithm: the number of steps must be >= 1, got " + std::to_string(num_steps));
  Path geodesic = Interpolate(topology, a, b, num_steps, material, options, report);
  const Positions velocity = static_cast<double>(num_steps) * (geodesic[1] - geodesic[0]);
  if (path) *path = std::move(geodesic);
  return velocity;
}

namespace {

Eigen::SparseMatrix<double> BlocksToSparse(const SystemStructure& structure, const SystemEvaluator& evaluator,
                                           double scale) {
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(evaluator.blocks().size());
  for (int a = 0; a < structure.num_vertices(); ++a)
    for (int k = structure.row_start(a); k < structure.row_start(a + 1); ++k) {
      const int b = structure.block_col(k);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) triplets.emplace_back(3 * a + r, 3 * b + c, scale * evaluator.block(k)[3 * r + c]);
    }
  Eigen::SparseMatrix<double> out(3 * structure.num_vertices(), 3 * structure.num_vertices());
  out.setFromTriplets(triplets.begin(), triplets.end());
  return out;
}

}  // namespace

Eigen::SparseMatrix<double> RestHessian(const Topology& topology, const Positions& shape, const Material& material,
                                        int num_threads) {
  material.Validate();
  CheckShape(topology, shape, "the shape");
  const SystemStructure structure(topology, ActiveModelOf(topology, material, {}));
  SystemEvaluator evaluator(&structure, material, num_threads);
  if (!evaluator.EvaluateJacobianAtRest(shape)) throw Error("metric: not finite (degenerate triangle)");
  return BlocksToSparse(structure, evaluator, -1.0);
}

ExtrapolationSystem EvaluateExtrapolationSystem(const Topology& topology, const Positions& previous,
                                                const Positions& current, const Positions& next,
                                                const Material& material, bool jacobian) {
  material.Validate();
  CheckShape(topology, previous, "s_{k-1}");
  CheckShape(topology, current, "s_k");
  CheckShape(topology, next, "s_{k+1}");
  const SystemStructure structure(topology, ActiveModelOf(topology, material, {}));
  SystemEvaluator evaluator(&structure, material, 1);
  evaluator.SetStep(previous, current);
  if (!evaluator.Evaluate(next.data(), jacobian))
    throw Error("extrapolation: F is not finite at s_{k+1} (degenerate triangle)");
  ExtrapolationSystem out;
  out.residual = evaluator.residual();
  if (jacobian) out.jacobian = BlocksToSparse(structure, evaluator, 1.0);
  return out;
}

}  // namespace shellspace
