#include "solvers/path_newton.h"
#include "core/parallel.h"
#include "linalg/serial_threads.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <limits>
#include <memory>

#include <Eigen/CholmodSupport>
#include <Eigen/SparseCore>

#include "shellspace/bending_cost.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/element_derivatives.h"
#include "shellspace/membrane_cost.h"
#include "shellspace/reference.h"

namespace shellspace {
namespace internal {
namespace {

// One element's energy, gradient and Hessian in local order (undeformed vertices,
// then deformed), from either source.
template <int kNumVertices>
struct Element {
  static constexpr int kSize = 6 * kNumVertices;
  double energy = 0.0;
  Eigen::Matrix<double, kSize, 1> gradient;
  Eigen::Matrix<double, kSize, kSize> hessian;
};

// `order`: what is computed (kValue: the energy; kGradient: and the gradient;
// kHessian: and the Hessian). The autodiff source computes the Hessian for kGradient too.
// `variables`: with respect to which shapes (the hand-derived source only; autodiff
// computes both).
using reference::ElementOrder;
using reference::ElementVariables;

bool EvaluateMembraneElement(HessianSource source, const Material& m, const double* const x[3],
                             const double* const y[3], ElementOrder order, Element<3>* out,
                             ElementVariables variables = ElementVariables::kBoth) {
  if (source == HessianSource::kHandDerived) {
    Eigen::Vector3d xv[3], yv[3];
    for (int i = 0; i < 3; ++i) xv[i] = Eigen::Map<const Eigen::Vector3d>(x[i]), yv[i] = Eigen::Map<const Eigen::Vector3d>(y[i]);
    const reference::MembraneElement e = reference::MembraneTriangle(xv, yv, m.mu, m.lambda, order, variables);
    out->energy = e.energy;
    if (order != ElementOrder::kValue) out->gradient = e.gradient;
    if (order == ElementOrder::kHessian) out->hessian = e.hessian;
    return std::isfinite(e.energy);
  }
  const MembraneCost functor(m.mu, m.lambda);
  if (order == ElementOrder::kValue) {
    double r[4];
    if (!functor(x[0], x[1], x[2], y[0], y[1], y[2], r)) return false;
    out->energy = 0.5 * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
    return true;
  }
  const auto d = ComputeElementDerivatives<4, 6>(functor, {x[0], x[1], x[2], y[0], y[1], y[2]});
  out->energy = d.cost;
  out->gradient = d.gradient;
  out->hessian = d.hessian;
  return d.ok;
}

bool EvaluateHingeElement(HessianSource source, const double* const x[4], const double* const y[4],
                          ElementOrder order, Element<4>* out, ElementVariables variables = ElementVariables::kBoth) {
  if (source == HessianSource::kHandDerived) {
    Eigen::Vector3d xv[4], yv[4];
    for (int i = 0; i < 4; ++i) xv[i] = Eigen::Map<const Eigen::Vector3d>(x[i]), yv[i] = Eigen::Map<const Eigen::Vector3d>(y[i]);
    const reference::HingeElement e = reference::HingeBending(xv, yv, order, variables);
    out->energy = e.energy;
    if (order != ElementOrder::kValue) out->gradient = e.gradient;
    if (order == ElementOrder::kHessian) out->hessian = e.hessian;
    return std::isfinite(e.energy);
  }
  const HingeBendingCost functor(1.0);  // unweighted: 1/2 r^2 = W_e
  if (order == ElementOrder::kValue) {
    double r;
    if (!functor(x[0], x[1], x[2], x[3], y[0], y[1], y[2], y[3], &r)) return false;
    out->energy = 0.5 * r * r;
    return true;
  }
  const auto d = ComputeElementDerivatives<1, 8>(functor, {x[0], x[1], x[2], x[3], y[0], y[1], y[2], y[3]});
  out->energy = d.cost;
  out->gradient = d.gradient;
  out->hessian = d.hessian;
  return d.ok;
}

// The Gauss-Newton model of one element from the functor's residuals r and their
// Jacobian J (first-order Jets): cost 1/2 |r|^2, gradient J^T r, matrix J^T J.
template <int kNumResiduals, int kNumBlocks, typename Functor>
bool GaussNewtonElement(const Functor& functor, const std::array<const double*, kNumBlocks>& blocks,
                        Element<kNumBlocks / 2>* out) {
  constexpr int N = 3 * kNumBlocks;
  using J = ceres::Jet<double, N>;
  std::array<J, N> x;
  for (int b = 0; b < kNumBlocks; ++b)
    for (int c = 0; c < 3; ++c) x[3 * b + c] = J(blocks[b][c], 3 * b + c);
  std::array<J, kNumResiduals> r;
  if (!CallWithBlocks(functor, x.data(), r.data(), std::make_index_sequence<kNumBlocks>())) return false;
  Eigen::Matrix<double, kNumResiduals, N> jacobian;
  Eigen::Matrix<double, kNumResiduals, 1> values;
  for (int i = 0; i < kNumResiduals; ++i) jacobian.row(i) = r[i].v.transpose(), values[i] = r[i].a;
  out->energy = 0.5 * values.squaredNorm();
  out->gradient = jacobian.transpose() * values;
  out->hessian = jacobian.transpose() * jacobian;
  return true;
}

}  // namespace

PathNewtonProblem::PathNewtonProblem(const Topology& topology, const Material& material, int num_steps,
                                     std::vector<VertexDofs> dofs, std::vector<bool> fixed, HessianSource source,
                                     int num_threads, bool reduce_model)
    : topology_(topology),
      material_(material),
      num_steps_(num_steps),
      dofs_(std::move(dofs)),
      fixed_(std::move(fixed)),
      source_(source),
      num_threads_(std::max(1, num_threads)),
      reduce_model_(reduce_model),
      model_(FindActiveModel(topology, fixed_, true, material.bending_weight > 0.0, reduce_model)) {
  if (num_steps_ < 2 || static_cast<int>(dofs_.size()) != num_steps_ - 1)
    throw Error("path Newton: need K >= 2 and DOFs for each of the K - 1 inner shapes");
  shape_offset_.assign(num_steps_ + 1, 0);
  for (int k = 1; k < num_steps_; ++k) {
    shape_offset_[k] = num_unknowns_;
    num_unknowns_ += dofs_[k - 1].num_dofs;
  }
  BuildPattern();
}

bool PathNewtonProblem::Matches(const Topology& topology, const Material& material, int num_steps,
                                const std::vector<VertexDofs>& dofs, const std::vector<bool>& fixed,
                                HessianSource source, int num_threads, bool reduce_model) const {
  if (&topology != &topology_ || material.mu != material_.mu || material.lambda != material_.lambda ||
      material.bending_weight != material_.bending_weight || num_steps != num_steps_ || fixed != fixed_ ||
      source != source_ || std::max(1, num_threads) != num_threads_ || reduce_model != reduce_model_ ||
      dofs.size() != dofs_.size())
    return false;
  for (std::size_t k = 0; k < dofs.size(); ++k)
    if (dofs[k].dims != dofs_[k].dims) return false;
  return true;
}

void PathNewtonProblem::Rebind(const std::vector<VertexDofs>& dofs) {
  // The offsets stay: they follow this problem's breadth-first order (BuildPattern).
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    dofs_[k].basis = dofs[k].basis;
    dofs_[k].gauge_vertices = dofs[k].gauge_vertices;
  }
}

void PathNewtonProblem::SetDroppedEnergy(const Path& path) {
  dropped_energy_ = DroppedPathEnergy(topology_, path, material_, model_);
}

ModelSize PathNewtonProblem::modelled() const { return PathModelSize(model_, num_steps_, dofs_); }

ModelSize PathNewtonProblem::full() const {
  return FullPathModelSize(topology_, num_steps_, true, material_.bending_weight > 0.0);
}

void PathNewtonProblem::BuildPattern() {
  const int m = topology_.num_vertices;
  neighbours_.assign(m, {});
  auto connect = [this](const int* v, int n) {
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) neighbours_[v[a]].push_back(v[b]);
  };
  for (int f : model_.faces) connect(topology_.faces.row(f).data(), 3);
  for (int e : model_.hinges) {
    const Hinge& h = topology_.hinges[e];
    const int v[4] = {h.i, h.j, h.k, h.l};
    connect(v, 4);
  }
  for (auto& list : neighbours_) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }
  // Vertices in breadth-first order over the element adjacency: the unknowns of each
  // shape, the Hessian's columns and the elements' evaluation order follow it, so that
  // neighbouring elements write neighbouring columns (meshes come numbered in any
  // order: the faces' edges join vertices 2000 apart on average, and scattering
  // their element Hessians was half the evaluation, nearly every write a cache miss).
  order_.clear();
  order_.reserve(m);
  std::vector<char> seen(m, 0);
  for (int root = 0; root < m; ++root) {
    if (seen[root]) continue;
    seen[root] = 1;
    std::size_t head = order_.size();
    order_.push_back(root);
    for (; head < order_.size(); ++head)
      for (int u : neighbours_[order_[head]])
        if (!seen[u]) seen[u] = 1, order_.push_back(u);
  }
  rank_.assign(m, 0);
  for (int i = 0; i < m; ++i) rank_[order_[i]] = i;
  const auto by_rank = [this](int a, int b) { return rank_[a] < rank_[b]; };
  for (auto& list : neighbours_) std::sort(list.begin(), list.end(), by_rank);
  for (VertexDofs& d : dofs_) {
    int offset = 0;
    for (int v : order_) d.offset[v] = offset, offset += d.dims[v];
  }
  const auto SlotOf = [&](const std::vector<int>& list, int value) {
    return static_cast<int>(std::lower_bound(list.begin(), list.end(), value, by_rank) - list.begin());
  };
  face_slots_.resize(model_.faces.size());
  for (size_t i = 0; i < model_.faces.size(); ++i) {
    const int f = model_.faces[i];
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) face_slots_[i][3 * p + q] = SlotOf(neighbours_[topology_.faces(f, p)], topology_.faces(f, q));
  }
  hinge_slots_.resize(model_.hinges.size());
  for (size_t i = 0; i < model_.hinges.size(); ++i) {
    const Hinge& h = topology_.hinges[model_.hinges[i]];
    const int v[4] = {h.i, h.j, h.k, h.l};
    for (int p = 0; p < 4; ++p)
      for (int q = 0; q < 4; ++q) hinge_slots_[i][4 * p + q] = SlotOf(neighbours_[v[p]], v[q]);
  }

  // Columns in reduced order: inner shape k, vertex v, DOF j. Rows of a column: the
  // neighbours' DOFs in the previous shape, then in the same shape up to the diagonal.
  std::vector<int> outer(num_unknowns_ + 1, 0);
  std::vector<int> inner;
  position_.assign(num_steps_, {});
  for (int k = 1; k < num_steps_; ++k) {
    const VertexDofs& d = dofs_[k - 1];
    position_[k].assign(m, {});
    for (int v : order_) {
      const int slots = static_cast<int>(neighbours_[v].size());
      position_[k][v].assign(2 * slots, {-1, -1, -1});
      for (int j = 0; j < d.dims[v]; ++j) {
        const int column = shape_offset_[k] + d.offset[v] + j;
        if (k > 1) {
          const VertexDofs& p = dofs_[k - 2];
          for (int s = 0; s < slots; ++s) {
            const int u = neighbours_[v][s];
            if (p.dims[u] == 0) continue;
            position_[k][v][2 * s + 1][j] = static_cast<int>(inner.size());
            for (int i = 0; i < p.dims[u]; ++i) inner.push_back(shape_offset_[k - 1] + p.offset[u] + i);
          }
        }
        for (int s = 0; s < slots; ++s) {
          const int u = neighbours_[v][s];
          if (rank_[u] > rank_[v] || d.dims[u] == 0) continue;
          position_[k][v][2 * s][j] = static_cast<int>(inner.size());
          const int rows = u == v ? j + 1 : d.dims[u];
          for (int i = 0; i < rows; ++i) inner.push_back(shape_offset_[k] + d.offset[u] + i);
        }
        outer[column + 1] = static_cast<int>(inner.size());
      }
    }
  }
  pattern_.resize(num_unknowns_, num_unknowns_);
  pattern_.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), pattern_.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), pattern_.innerIndexPtr());
  std::fill(pattern_.valuePtr(), pattern_.valuePtr() + inner.size(), 0.0);
  BuildPartition();
}

// The breadth-first order (order_) cut into num_threads_ contiguous runs (regions with
// short boundaries); each thread's elements are those touching one of its vertices,
// in the order of their first vertex in order_.
void PathNewtonProblem::BuildPartition() {
  const int m = topology_.num_vertices;
  const int threads = std::max(1, std::min(num_threads_, m));
  partition_.owner.assign(m, 0);
  for (int i = 0; i < m; ++i) partition_.owner[order_[i]] = static_cast<int>(static_cast<long long>(i) * threads / m);
  // Elements 0 .. count - 1 (n vertices each, vertices_of(i)) to the lists of the
  // threads owning one of their vertices, each list ordered by the element's first
  // vertex in order_.
  auto distribute = [&](int count, int n, const auto& vertices_of, std::vector<std::vector<int>>* lists) {
    lists->assign(threads, {});
    std::vector<int> first(count, m);
    for (int i = 0; i < count; ++i) {
      const std::array<int, 4> v = vertices_of(i);
      int owners[4];
      for (int a = 0; a < n; ++a) owners[a] = partition_.owner[v[a]], first[i] = std::min(first[i], rank_[v[a]]);
      std::sort(owners, owners + n);
      for (int a = 0; a < n; ++a)
        if (a == 0 || owners[a] != owners[a - 1]) (*lists)[owners[a]].push_back(i);
    }
    for (auto& list : *lists)
      std::stable_sort(list.begin(), list.end(), [&first](int a, int b) { return first[a] < first[b]; });
  };
  distribute(static_cast<int>(model_.faces.size()), 3,
             [this](int i) {
               const int f = model_.faces[i];
               return std::array<int, 4>{topology_.faces(f, 0), topology_.faces(f, 1), topology_.faces(f, 2), -1};
             },
             &partition_.faces);
  distribute(static_cast<int>(model_.hinges.size()), 4,
             [this](int i) {
               const Hinge& h = topology_.hinges[model_.hinges[i]];
               return std::array<int, 4>{h.i, h.j, h.k, h.l};
             },
             &partition_.hinges);
}

template <int n>
void PathNewtonProblem::Scatter(int thread, int step, const std::array<int, n>& vertices,
                                const std::array<int, n * n>& slots, const double* gradient, const double* hessian,
                                int ld, double* values) const {
  const int m = topology_.num_vertices;
  const std::vector<int>& owner = partition_.owner;
  // Local node a: shape step - 1 (a < n) or step (a >= n), vertex vertices[a % n].
  auto shape_of = [step](int a) { return a < n ? step - 1 : step; };
  auto inner = [this](int shape) { return shape >= 1 && shape < num_steps_; };
  for (int a = 0; a < 2 * n; ++a) {
    const int sa = shape_of(a), va = vertices[a % n];
    if (!inner(sa)) continue;
    if (owner[va] == thread) {
      const Eigen::Index index = 3 * (static_cast<Eigen::Index>(sa - 1) * m + va);
      double* g = full_gradient_.data() + index;
      double* magnitude = gradient_magnitude_.data() + index;
      for (int c = 0; c < 3; ++c) g[c] += gradient[3 * a + c], magnitude[c] += std::abs(gradient[3 * a + c]);
    }
    if (!values) continue;
    const VertexDofs& da = dofs_[sa - 1];
    if (da.dims[va] == 0) continue;
    for (int b = 0; b < 2 * n; ++b) {
      const int sb = shape_of(b), vb = vertices[b % n];
      const int rel = sb - sa;
      if (!inner(sb) || rel < 0 || owner[vb] != thread) continue;  // the lower triangle comes from (b, a)
      const std::array<int, 3>& pos = position_[sb][vb][2 * slots[(b % n) * n + (a % n)] + rel];
      if (pos[0] < 0) continue;
      const VertexDofs& db = dofs_[sb - 1];
      // The 3 x 3 block, column-major in the element Hessian with leading dimension ld.
      Eigen::Matrix3d block;
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) block(r, c) = hessian[(3 * b + c) * ld + 3 * a + r];
      const int rows = da.dims[va], cols = db.dims[vb];
      if (rows < 3 || cols < 3) block = da.basis[va].transpose() * block * db.basis[vb];
      const bool diagonal = rel == 0 && va == vb;
      for (int j = 0; j < cols; ++j) {
        const int limit = diagonal ? j + 1 : rows;
        for (int i = 0; i < limit; ++i) values[pos[j] + i] += block(i, j);
      }
    }
  }
}

double PathNewtonProblem::Energy(const Path& path) const {
  double energy = 0.0;
  Element<3> face;
  Element<4> hinge;
  for (int k = 1; k <= num_steps_; ++k) {
    const double* x = path[k - 1].data();
    const double* y = path[k].data();
    for (int f : model_.faces) {
      const int v[3] = {topology_.faces(f, 0), topology_.faces(f, 1), topology_.faces(f, 2)};
      const double* xs[3] = {x + 3 * v[0], x + 3 * v[1], x + 3 * v[2]};
      const double* ys[3] = {y + 3 * v[0], y + 3 * v[1], y + 3 * v[2]};
      if (!EvaluateMembraneElement(source_, material_, xs, ys, ElementOrder::kValue, &face))
        return std::numeric_limits<double>::infinity();
      energy += face.energy;
    }
    for (int e : model_.hinges) {
      const Hinge& h = topology_.hinges[e];
      const double* xs[4] = {x + 3 * h.i, x + 3 * h.j, x + 3 * h.k, x + 3 * h.l};
      const double* ys[4] = {y + 3 * h.i, y + 3 * h.j, y + 3 * h.k, y + 3 * h.l};
      if (!EvaluateHingeElement(source_, xs, ys, ElementOrder::kValue, &hinge)) return std::numeric_limits<double>::infinity();
      energy += material_.bending_weight * hinge.energy;
    }
  }
  energy = num_steps_ * energy + dropped_energy_;
  return std::isfinite(energy) ? energy : std::numeric_limits<double>::infinity();
}

double PathNewtonProblem::Evaluate(const Path& path, Eigen::VectorXd* gradient, double* el_residual,
                                   Eigen::SparseMatrix<double>* hessian, double* gradient_scale,
                                   bool gauss_newton) const {
  const int m = topology_.num_vertices;
  const double K = num_steps_;
  const bool want_hessian = hessian != nullptr;
  const ElementOrder order = want_hessian ? ElementOrder::kHessian : ElementOrder::kGradient;
  if (want_hessian && hessian->nonZeros() != pattern_.nonZeros()) *hessian = pattern_;
  const Eigen::Index nnz = pattern_.nonZeros();
  const int threads = static_cast<int>(partition_.faces.size());
  double* values = want_hessian ? hessian->valuePtr() : nullptr;
  full_gradient_.setZero(3 * static_cast<Eigen::Index>(m) * (num_steps_ - 1));
  gradient_magnitude_.setZero(full_gradient_.size());
  if (want_hessian) {
    RunOnThreads(threads, [&](int t) {
      std::fill(values + nnz * t / threads, values + nnz * (t + 1) / threads, 0.0);
    });
  }
  std::vector<double> energies(threads, 0.0);
  std::vector<int> finite(threads, 1);
  // Owner computes: thread t evaluates the elements touching its vertices and writes
  // only their gradient entries and the Hessian columns of their nodes (race-free,
  // straight into the output); elements on a partition boundary are evaluated twice.
  auto work = [&](int t) {
    const std::vector<int>& owner = partition_.owner;
    Element<3> face;
    Element<4> hinge;
    const MembraneCost membrane(material_.mu, material_.lambda);
    const HingeBendingCost bending(1.0);
    for (int k = 1; k <= num_steps_; ++k) {
      const double* x = path[k - 1].data();
      const double* y = path[k].data();
      // The end shapes are fixed: the first and last segments vary on one side only.
      // With the membrane Hessian assembled block by block too, a full evaluation on
      // the faces (K = 4, 2 threads) took 0.120-0.123 s against 0.132-0.137 s.
      const ElementVariables variables = k == 1 ? ElementVariables::kDeformed
                                         : k == num_steps_ ? ElementVariables::kUndeformed
                                                           : ElementVariables::kBoth;
      for (int i : partition_.faces[t]) {
        const int f = model_.faces[i];
        const std::array<int, 3> v = {topology_.faces(f, 0), topology_.faces(f, 1), topology_.faces(f, 2)};
        const double* xs[3] = {x + 3 * v[0], x + 3 * v[1], x + 3 * v[2]};
        const double* ys[3] = {y + 3 * v[0], y + 3 * v[1], y + 3 * v[2]};
        const bool ok = gauss_newton ? GaussNewtonElement<4, 6>(membrane, {xs[0], xs[1], xs[2], ys[0], ys[1], ys[2]}, &face)
                                     : EvaluateMembraneElement(source_, material_, xs, ys, order, &face, variables);
        if (!ok) finite[t] = 0;
        if (owner[v[0]] == t) energies[t] += K * face.energy;
        face.gradient *= K;
        if (want_hessian) face.hessian *= K;
        Scatter<3>(t, k, v, face_slots_[i], face.gradient.data(), face.hessian.data(), 18, values);
      }
      if (material_.bending_weight <= 0.0) continue;
      const double w = K * material_.bending_weight;
      for (int i : partition_.hinges[t]) {
        const Hinge& h = topology_.hinges[model_.hinges[i]];
        const std::array<int, 4> v = {h.i, h.j, h.k, h.l};
        const double* xs[4] = {x + 3 * h.i, x + 3 * h.j, x + 3 * h.k, x + 3 * h.l};
        const double* ys[4] = {y + 3 * h.i, y + 3 * h.j, y + 3 * h.k, y + 3 * h.l};
        const bool ok =
            gauss_newton
                ? GaussNewtonElement<1, 8>(bending, {xs[0], xs[1], xs[2], xs[3], ys[0], ys[1], ys[2], ys[3]}, &hinge)
                : EvaluateHingeElement(source_, xs, ys, order, &hinge, variables);
        if (!ok) finite[t] = 0;
        if (owner[v[0]] == t) energies[t] += w * hinge.energy;
        hinge.gradient *= w;
        if (want_hessian) hinge.hessian *= w;
        Scatter<4>(t, k, v, hinge_slots_[i], hinge.gradient.data(), hinge.hessian.data(), 24, values);
      }
    }
  };
  RunOnThreads(threads, work);
  double total_energy = 0.0;
  bool all_finite = true;
  for (int t = 0; t < threads; ++t) total_energy += energies[t], all_finite = all_finite && finite[t];
  // Reduce the gradient and take the Euler-Lagrange residual over non-fixed vertices.
  gradient->setZero(num_unknowns_);
  double el = 0.0, scale = 0.0;
  const Eigen::VectorXd& g = full_gradient_;
  for (int k = 1; k < num_steps_; ++k) {
    const VertexDofs& d = dofs_[k - 1];
    for (int v = 0; v < m; ++v) {
      const Eigen::Vector3d gv = g.segment<3>(3 * (static_cast<Eigen::Index>(k - 1) * m + v));
      if (fixed_.empty() || !fixed_[v]) {
        el = std::max(el, gv.cwiseAbs().maxCoeff());
        scale = std::max(scale, gradient_magnitude_.segment<3>(3 * (static_cast<Eigen::Index>(k - 1) * m + v)).maxCoeff());
      }
      if (d.dims[v] > 0)
        gradient->segment(shape_offset_[k] + d.offset[v], d.dims[v]) = d.basis[v].leftCols(d.dims[v]).transpose() * gv;
    }
  }
  *el_residual = el;
  if (gradient_scale) *gradient_scale = scale;
  return all_finite ? total_energy + dropped_energy_ : std::numeric_limits<double>::infinity();
}

Eigen::VectorXd PathNewtonProblem::CoordinateMagnitudes(const Path& path) const {
  Eigen::VectorXd magnitude(num_unknowns_);
  for (int k = 1; k < num_steps_; ++k) {
    const VertexDofs& d = dofs_[k - 1];
    for (int v = 0; v < topology_.num_vertices; ++v)
      if (d.dims[v] > 0)
        magnitude.segment(shape_offset_[k] + d.offset[v], d.dims[v]).setConstant(path[k].row(v).cwiseAbs().maxCoeff());
  }
  return magnitude;
}

void PathNewtonProblem::Step(const Eigen::VectorXd& step, double alpha, Path* path) const {
  for (int k = 1; k < num_steps_; ++k) {
    const VertexDofs& d = dofs_[k - 1];
    for (int v = 0; v < topology_.num_vertices; ++v) {
      if (d.dims[v] == 0) continue;
      const Eigen::Vector3d delta =
          d.basis[v].leftCols(d.dims[v]) * step.segment(shape_offset_[k] + d.offset[v], d.dims[v]);
      (*path)[k].row(v) += alpha * delta.transpose();
    }
  }
}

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

// The relative price of the linear algebra's flops, for the decisions to reuse a
// factorization (made on flop counts, not timings, so that runs are reproducible).
// Factorizations run at several GFlop/s (supernodal, BLAS 3), triangular solves and the
// sparse Hessian product are memory bound: with a CG flop worth 2 factorization flops
// one factorization of a K = 4 ladder diagonal's three blocks on the faces is modelled
// as 37 CG iterations. Measured (2 cores, blocks factorized concurrently, CG's pieces
// parallel): 0.115-0.125 s against ~0.015 s, ~8. The weight stays where the solves are
// fastest: on a transport rung's diagonal, 1 factorization and 23 CG iterations took
// 1.00-1.05 s; with the weight 9 (3 factorizations, 13 CG iterations) 1.05-1.21 s, with
// 5 1.37-1.49 s.
constexpr double kCgFlopWeight = 2.0;
// Factors are reused only where a factorization costs at least this many CG
// iterations, as modelled (faces: 37 for a K = 4 diagonal, 33 for K = 2; 10 x 10
// plate: 2.5 to 3.5, where reuse saves nothing and only perturbs the hard cases'
// trajectories).
constexpr double kMinReuseRatio = 8.0;
// CG stops at a residual of this fraction of the requested EL tolerance at the latest:
// a tighter linear solve would only overshoot it.
constexpr double kToleranceForcing = 0.1;
// The forcing of CG once a loose step has been taken back (MinimizePathEnergyNewton).
constexpr double kTightForcing = 1e-12;

// How a CG solve ended.
struct CgResult {
  int iterations = 0;
  bool reached = true;             // the forcing residual was reached
  bool negative_curvature = false; // truncated at a direction of non-positive curvature
};

// Solves H d = -g for a Newton direction, H given by its upper triangle.
class NewtonSystem {
 public:
  NewtonSystem(const PathNewtonProblem& problem, NewtonLinearSolver solver, int ordering)
      : problem_(problem), solver_(solver), ordering_(ordering) {
    // (K = 2: one block; kBlockPcg then differs from kCholesky only where H is indefinite:
    // CG on H preconditioned by the Gauss-Newton factorization instead of a Gauss-Newton step.)
  }

  // With `allow_shift` false: factorizes H (or its diagonal blocks) as it is and
  // returns false if that is not positive definite. With `allow_shift`: shifts as
  // needed; returns true. `shift` is the largest shift used.
  bool Factorize(const Eigen::SparseMatrix<double>& hessian, bool allow_shift, double* shift) {
    *shift = 0.0;
    have_factors_ = false;
    if (solver_ == NewtonLinearSolver::kCholesky) {
      full_.Analyze(hessian, ordering_);
      if (!allow_shift) return full_.TryFactorize(hessian);
      *shift = full_.Factorize(hessian);
      return true;
    }
    // The blocks are factorized concurrently on the problem's threads (BLAS then runs
    // single-threaded, SerialBlas). Faces transport (bench_transport 4 1, 2 cores):
    // 8.2-9.2 s against 9.3-9.9 s with the blocks one after the other.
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

  // A new solve on the same problem: the symbolic analyses stay, factors and shifts
  // are forgotten.
  void Reset() {
    have_factors_ = false;
    full_.ResetShift();
    for (auto& block : blocks_) block->ResetShift();
  }
  const PathNewtonProblem& problem() const { return problem_; }
  NewtonLinearSolver solver() const { return solver_; }
  int ordering() const { return ordering_; }

  // kBlockPcg: block factors (positive definite, of H or of the Gauss-Newton matrix at
  // an earlier iterate) are in place and can precondition CG on a later H.
  bool block_preconditioned() const { return solver_ == NewtonLinearSolver::kBlockPcg; }
  bool has_factors() const { return have_factors_; }

  // kBlockPcg, in factorization flops: one factorization of the blocks, and one CG
  // iteration on `hessian` (the triangular solves and the product with H).
  double FactorizationWork() const {
    double flops = 0.0;
    for (const auto& block : blocks_) flops += block->flops();
    return flops;
  }
  double CgIterationWork(const Eigen::SparseMatrix<double>& hessian) const {
    double flops = 4.0 * static_cast<double>(hessian.nonZeros());
    for (const auto& block : blocks_) flops += 4.0 * block->factor_nonzeros();
    return kCgFlopWeight * flops;
  }

  // kCholesky: the Newton step. kBlockPcg: CG from zero to a relative residual
  // `forcing`, truncated at negative curvature and after `max_iterations`.
  Eigen::VectorXd Solve(const Eigen::SparseMatrix<double>& hessian, const Eigen::VectorXd& gradient, double forcing,
                        int max_iterations, CgResult* result) const {
    *result = CgResult();
    if (solver_ == NewtonLinearSolver::kCholesky) return full_.Solve(-gradient);
    Eigen::VectorXd x = Eigen::VectorXd::Zero(gradient.size());
    Eigen::VectorXd r = -gradient;
    Eigen::VectorXd z = Precondition(r);
    Eigen::VectorXd p = z;
    double rz = r.dot(z);
    const double target = forcing * gradient.norm();
    result->reached = false;
    for (int i = 0; i < max_iterations; ++i) {
      const Eigen::VectorXd& hp = Multiply(hessian, p);
      const double curvature = p.dot(hp);
      ++result->iterations;
      if (curvature <= 0.0) {
        if (i == 0) x = z;  // preconditioned steepest descent, a descent direction
        result->negative_curvature = true;
        break;
      }
      const double alpha = rz / curvature;
      x += alpha * p;
      r -= alpha * hp;
      if (r.norm() <= target) {
        result->reached = true;
        break;
      }
      z = Precondition(r);
      const double rz_next = r.dot(z);
      p = z + (rz_next / rz) * p;
      rz = rz_next;
    }
    return x;
  }

 private:
  // H p for H given by its upper triangle, on the problem's threads: each takes a run of
  // columns of about equal non-zeros and accumulates into its own vector (the upper
  // triangle's entries scatter into other threads' rows), summed at the end.
  const Eigen::VectorXd& Multiply(const Eigen::SparseMatrix<double>& h, const Eigen::VectorXd& p) const {
    const int n = static_cast<int>(h.cols());
    const int threads = std::max(1, std::min(problem_.num_threads(), n / 1024));
    products_.resize(threads);
    const int* outer = h.outerIndexPtr();
    const int* inner = h.innerIndexPtr();
    const double* values = h.valuePtr();
    auto first_column = [&](int t) {
      const int target = static_cast<int>(static_cast<long long>(h.nonZeros()) * t / threads);
      return static_cast<int>(std::lower_bound(outer, outer + n, target) - outer);
    };
    RunOnThreads(threads, [&](int t) {
      Eigen::VectorXd& y = products_[t];
      y.setZero(n);
      const int end = t + 1 == threads ? n : first_column(t + 1);
      for (int j = first_column(t); j < end; ++j) {
        const double pj = p[j];
        double sum = 0.0;
        for (int k = outer[j]; k < outer[j + 1]; ++k) {
          const int i = inner[k];
          const double v = values[k];
          if (i == j) {
            sum += v * pj;
          } else {
            y[i] += v * pj;
            sum += v * p[i];
          }
        }
        y[j] += sum;
      }
    });
    for (int t = 1; t < threads; ++t) products_[0] += products_[t];
    return products_[0];
  }

  // The blocks' solves are independent (each factor has its own CHOLMOD workspace) and
  // run on the problem's threads, whole blocks dealt round-robin. Where the blocks do
  // not divide evenly (K = 4: three blocks on two threads), each of the last B mod T
  // blocks is solved in halves on two threads, its forward half first on one and its
  // backward half last on another: two threads then do 1.5 solves each instead of 2 and
  // 1. Faces transport, rungs 2-4, the K = 4 diagonals' linear solves (one block
  // factorization and ~20 CG iterations each): 0.36-0.56 s against 0.37-0.61 s in 3
  // alternating runs (with the kept workspaces).
  Eigen::VectorXd Precondition(const Eigen::VectorXd& r) const {
    Eigen::VectorXd z = r;
    const int num_blocks = static_cast<int>(blocks_.size());
    const int threads = std::max(1, std::min(problem_.num_threads(), num_blocks));
    const int whole = num_blocks - num_blocks % threads;  // blocks [0, whole) solved whole
    std::vector<std::atomic<bool>> forward_done(num_blocks);
    for (auto& flag : forward_done) flag = false;
    auto data = [&](int b) { return z.data() + problem_.shape_offset(b + 1); };
    RunOnThreads(threads, [&](int t) {
      for (int b = whole; b < num_blocks; ++b)  // forward halves first
        if ((threads - 1 - (b - whole)) % threads == t) {
          blocks_[b]->Forward(data(b));
          forward_done[b] = true;
        }
      for (int b = t; b < whole; b += threads) {
        blocks_[b]->Forward(data(b));
        blocks_[b]->Backward(data(b));
      }
      for (int b = whole; b < num_blocks; ++b)  // backward halves last
        if ((b - whole) % threads == t) {
          while (!forward_done[b]) std::this_thread::yield();
          blocks_[b]->Backward(data(b));
        }
    });
    return z;
  }

  const PathNewtonProblem& problem_;
  NewtonLinearSolver solver_;
  int ordering_;
  ShiftedCholesky full_;
  std::vector<std::unique_ptr<ShiftedCholesky>> blocks_;
  bool have_factors_ = false;
  mutable std::vector<Eigen::VectorXd> products_;  // Multiply's per-thread sums
};

// 2 eps max_i sum_j |H_ij| |x_j| (H given by its upper triangle, x_j the magnitude of
// unknown j): the change of the gradient when the unknowns are rounded to double.
double HessianRoundingFloor(const Eigen::SparseMatrix<double>& hessian, const Eigen::VectorXd& magnitude) {
  Eigen::VectorXd row_sum = Eigen::VectorXd::Zero(magnitude.size());
  for (int j = 0; j < hessian.outerSize(); ++j)
    for (Eigen::SparseMatrix<double>::InnerIterator it(hessian, j); it; ++it) {
      const double h = std::abs(it.value());
      row_sum[it.row()] += h * magnitude[j];
      if (it.row() != j) row_sum[j] += h * magnitude[it.row()];
    }
  return 2 * std::numeric_limits<double>::epsilon() * (row_sum.size() ? row_sum.maxCoeff() : 0.0);
}

}  // namespace

class NewtonSolverState {
 public:
  // The system for `problem` with these settings, fresh or reset (analyses kept).
  NewtonSystem& System(const PathNewtonProblem& problem, NewtonLinearSolver solver, int ordering) {
    if (!system_ || &system_->problem() != &problem || system_->solver() != solver || system_->ordering() != ordering)
      system_ = std::make_unique<NewtonSystem>(problem, solver, ordering);
    system_->Reset();
    return *system_;
  }

 private:
  std::unique_ptr<NewtonSystem> system_;
};

PathNewtonCache::PathNewtonCache() : state_(std::make_unique<NewtonSolverState>()) {}
PathNewtonCache::~PathNewtonCache() = default;

PathNewtonProblem& PathNewtonCache::Problem(const Topology& topology, const Material& material, int num_steps,
                                            std::vector<VertexDofs> dofs, const std::vector<bool>& fixed,
                                            HessianSource source, int num_threads, bool reduce_model) {
  if (problem_ && problem_->Matches(topology, material, num_steps, dofs, fixed, source, num_threads, reduce_model)) {
    problem_->Rebind(dofs);
    return *problem_;
  }
  state_ = std::make_unique<NewtonSolverState>();  // its analyses belong to the old pattern
  problem_.reset();
  problem_ = std::make_unique<PathNewtonProblem>(topology, material, num_steps, std::move(dofs), fixed, source,
                                                 num_threads, reduce_model);
  return *problem_;
}

// The EL reduction of the last step above which the next one may reuse its Hessian
// (a chord step, see MinimizePathEnergyNewton).
constexpr double kChordReduction = 1e-2;
// The margin by which a chord step's predicted EL must meet the tolerance.
constexpr double kChordSafety = 2.0;

// A predicted decrease below this many ulps of E is not resolved by E.
constexpr double kUnresolvedDecrease = 1e3;

std::string Format(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3g", x);
  return buffer;
}

NewtonReport MinimizePathEnergyNewton(const PathNewtonProblem& problem, Path* path, const NewtonOptions& options,
                                      NewtonSolverState* state) {
  const Clock::time_point start = Clock::now();
  SerialBlas serial_blas(problem.num_threads());
  NewtonReport report;
  auto say = [&](const std::string& line) {
    if (options.progress) options.progress(line);
  };
  Eigen::VectorXd gradient, step;
  // (Evaluate gives both matrices the problem's pattern; the Gauss-Newton one only
  // where H is indefinite.)
  Eigen::SparseMatrix<double> hessian, gauss_newton_matrix;
  double el = 0.0, scale = 0.0;
  Clock::time_point t = Clock::now();
  double energy = problem.Evaluate(*path, &gradient, &el, &hessian, &scale);
  report.seconds_derivatives += SecondsSince(t);
  if (!std::isfinite(energy)) {
    report.termination = Termination::kDegenerate;
    report.message = "the initial path has a degenerate triangle (infinite energy)";
    report.energy = energy;
    report.seconds_total = SecondsSince(start);
    return report;
  }
  report.initial_el_residual = el;
  // The rounding floor: the larger of the gradient's own rounding (1e3 eps times the
  // largest sum of absolute element contributions) and the change of the gradient when
  // the unknowns are rounded (2 eps |H| |x|, at the initial path). The second dominates
  // where |H| is large against the gradient: stiff bending (eta = 1e2 on the unit
  // plate: 9.7e-8 against 3.2e-10, where Newton's quadratic convergence stops at
  // ~2.5e-7) and tiny deformations (element gradients cancel to ~|d|, H does not).
  const double floor =
      std::max(1e3 * std::numeric_limits<double>::epsilon() * scale,
               HessianRoundingFloor(hessian, problem.CoordinateMagnitudes(*path)));
  const double tolerance = std::max(options.tolerance, floor);
  report.tolerance = tolerance;
  const double initial_gradient_norm = gradient.norm();
  double previous_gradient_norm = 0.0;
  std::unique_ptr<NewtonSystem> own_system;
  if (!state) own_system = std::make_unique<NewtonSystem>(problem, options.linear_solver, options.ordering);
  NewtonSystem& system = state ? state->System(problem, options.linear_solver, options.ordering) : *own_system;
  double cg_work_since_factorization = 0.0;  // kBlockPcg: CG flops with the current factors
  bool last_solve_clean = false;             // the last CG solve reached its forcing residual
  bool factors_of_hessian = false;           // the factors are H's blocks (not Gauss-Newton)
  // Full Newton steps near the tolerance that no longer halve the residual mean it
  // has reached its rounding level; three in a row end the solve.
  double best_el = el;
  bool tight_forcing = false;  // CG forced to kTightForcing (after a loose step was taken back)
  int stalled = 0;
  int floor_rejections = 0;  // iterates within the floor that E showed not to be minima
  auto floor_note = [&]() -> std::string {
    if (floor_rejections == 0) return "";
    return "; the EL residual was within its rounding floor " + Format(tolerance) +
           " but E still decreased along Newton's direction, so no iterate is verified (near-degenerate "
           "triangles: a sliver's Hessian grows like 1 / width^3)";
  };
  int indefinite_iterations = 0;  // H not positive definite (Gauss-Newton or truncated CG steps)
  bool chord_step = false;        // `hessian` is the previous iterate's (see below)
  auto indefinite_note = [&]() -> std::string {
    if (indefinite_iterations < std::max(1, report.iterations / 4)) return "";
    return "; the Hessian was indefinite at " + std::to_string(indefinite_iterations) + " of " +
           std::to_string(report.iterations) +
           " iterations (their steps were Gauss-Newton or truncated at negative curvature): the path energy is "
           "not convex there, typically a compressed membrane with too little bending stiffness to resist "
           "wrinkling; a larger bending weight, more iterations or more continuation levels may converge";
  };
  for (;;) {
    const bool chord_now = chord_step;  // this iteration steps on the previous iterate's H
    report.el_history.push_back(el);
    if (el <= options.tolerance) {
      report.converged = true;
      report.termination = Termination::kConverged;
      char buffer[200];
      std::snprintf(buffer, sizeof(buffer), "converged: EL residual %.3g <= %.3g", el, tolerance);
      report.message = buffer;
      break;
    }
    if (stalled >= 3) {
      report.converged = el <= 10 * tolerance;
      report.termination = Termination::kStalled;
      char buffer[200];
      std::snprintf(buffer, sizeof(buffer), "%s: EL residual %.3g stalled at its rounding level (tolerance %.3g)",
                    report.converged ? "converged" : "not converged", el, tolerance);
      report.message = buffer;
      break;
    }
    // Newton where H is positive definite; where it is not, the Gauss-Newton matrix
    // J^T J (positive semi-definite, definite once the gauge is removed, shifted if
    // need be) gives the direction: a shifted indefinite H would only crawl (eta = 1e2
    // on the unit plate: shifts grow to 1.6e3, EL still 3.3 after 200 iterations).
    // With kBlockPcg (any K), J^T J's diagonal blocks only precondition CG on the
    // true H, truncated at negative curvature (at worst the preconditioned steepest
    // descent step, which is the block Gauss-Newton step): the positive-curvature part
    // of H's model is kept (same case: 171 iterations instead of 274).
    //
    // kBlockPcg keeps the block factors as long as they precondition well enough: they
    // are refreshed once the CG work done since they were computed exceeds the work of
    // computing them (a rent-or-buy rule: at most twice the cheaper choice's cost). A
    // solve with old factors stops CG at that budget, refactorizes and solves again.
    // Solves from a good start then factorize once instead of at every iteration (faces,
    // a transport rung's K = 4 diagonal: 3 Newton iterations, 1 factorization of the
    // three blocks, ~0.12 s, and 23 CG iterations of ~0.015 s, where fresh factors would
    // need 3 + 3 + 7 CG iterations but three factorizations).
    double shift = 0.0;
    bool newton = true;
    auto factorize = [&]() {
      t = Clock::now();
      newton = system.Factorize(hessian, false, &shift);
      factors_of_hessian = newton;
      ++report.factorizations;
      report.seconds_factorization += SecondsSince(t);
      if (!newton) {
        t = Clock::now();
        problem.Evaluate(*path, &gradient, &el, &gauss_newton_matrix, nullptr, true);
        report.seconds_derivatives += SecondsSince(t);
        t = Clock::now();
        system.Factorize(gauss_newton_matrix, true, &shift);
        report.seconds_factorization += SecondsSince(t);
        ++report.gauss_newton_iterations;
      }
      cg_work_since_factorization = 0.0;
    };
    const bool pcg = system.block_preconditioned();
    // Only after a clean solve: one that met negative curvature or its budget asks for
    // fresh factors (and, if H is indefinite, the Gauss-Newton ones); old factors would
    // otherwise keep giving truncated, preconditioned steepest-descent steps.
    const bool reuse = pcg && system.has_factors() && last_solve_clean && factors_of_hessian &&
                       system.FactorizationWork() >= kMinReuseRatio * system.CgIterationWork(hessian) &&
                       cg_work_since_factorization < system.FactorizationWork();
    if (!reuse) factorize();
    t = Clock::now();
    // Inexact Newton forcing term: |r| <= eta |g| with eta -> 0 as |g| does.
    const double gradient_norm = gradient.norm();
    double forcing = gradient_norm / std::max(initial_gradient_norm, 1e-300);
    // Old factors: CG stops where it reaches the forcing residual, while fresh ones
    // overshoot it, so the forcing is tightened to the Eisenstat-Walker choice
    // (|g_k| / |g_{k-1}|)^2 (without it the faces' K = 4 geodesic ended at EL 3.7e-8
    // instead of 1.8e-9, one step short of the requested 1.9e-8).
    if (reuse && previous_gradient_norm > 0.0)
      forcing = std::min(forcing, std::pow(gradient_norm / previous_gradient_norm, 2));
    // No tighter than reaching the requested tolerance needs: the step's linear model
    // then leaves a residual of a tenth of it (2-norm, above EL's max-norm).
    if (gradient_norm > 0.0)
      forcing = std::max(forcing, kToleranceForcing * options.tolerance / gradient_norm);
    forcing = std::clamp(forcing, kTightForcing, 0.1);
    if (tight_forcing) forcing = kTightForcing;
    const double step_forcing = forcing;
    previous_gradient_norm = gradient_norm;
    const int unlimited = 10 * static_cast<int>(gradient.size()) + 10;
    auto budget = [&]() {
      const double left = system.FactorizationWork() - cg_work_since_factorization;
      return std::max(1, static_cast<int>(left / system.CgIterationWork(hessian)));
    };
    CgResult cg;
    // With kBlockPcg CG runs on the true H (truncated at negative curvature); kCholesky
    // solves with H or, where H is indefinite, the Gauss-Newton matrix.
    step = system.Solve(pcg || newton ? hessian : gauss_newton_matrix, gradient, forcing,
                        reuse ? budget() : unlimited, &cg);
    report.cg_iterations += cg.iterations;
    if (pcg) cg_work_since_factorization += cg.iterations * system.CgIterationWork(hessian);
    if (reuse && !cg.reached && !cg.negative_curvature) {
      report.seconds_factorization += SecondsSince(t);
      factorize();
      t = Clock::now();
      step = system.Solve(hessian, gradient, forcing, unlimited, &cg);
      report.cg_iterations += cg.iterations;
      cg_work_since_factorization += cg.iterations * system.CgIterationWork(hessian);
    }
    // With old factors H's definiteness is not known; the step is a Newton step unless
    // CG stopped at its first direction (then it is preconditioned steepest descent).
    // (Negative curvature met later is typically rounding near the solution.)
    if (reuse && cg.negative_curvature && cg.iterations == 1) newton = false;
    if (!newton || cg.negative_curvature) ++indefinite_iterations;
    last_solve_clean = cg.reached && !cg.negative_curvature;
    report.seconds_factorization += SecondsSince(t);
    const double slope = gradient.dot(step);
    // Within the rounding floor (above the requested tolerance) the residual says
    // nothing more; E does: accept only if E cannot resolve the decrease the step
    // predicts. Otherwise the floor hides a point that is not a minimum, and accepting
    // it would return it unverified as "converged" (slivers of width 2e-13 in A: floor
    // 3.6e20 above EL 3.9e18 at a blend with E = 3.6e11; tests/test_extremes.cc).
    // While the residual still falls fast (tenfold in the last iteration: Newton's
    // quadratic phase) one more step is taken even within the floor, which is a worst
    // case: it usually reaches the requested tolerance (the line search accepts a
    // full step that lowers EL where E cannot resolve the decrease).
    const std::vector<double>& history = report.el_history;
    const bool falling_fast = history.size() >= 2 && el < 0.1 * history[history.size() - 2];
    if (el <= tolerance && !falling_fast) {
      if (-slope < kUnresolvedDecrease * std::numeric_limits<double>::epsilon() * std::abs(energy)) {
        report.converged = true;
        report.termination = Termination::kRoundingFloor;
        char buffer[200];
        // With slivers, whose |H| grows like 1/gap^3, the floor is a worst case and can be large.
        std::snprintf(buffer, sizeof(buffer),
                      "converged to the rounding floor: EL residual %.3g <= floor %.3g (requested %.3g)", el,
                      tolerance, options.tolerance);
        report.message = buffer;
        break;
      }
      ++floor_rejections;
    }
    if (report.iterations >= options.max_iterations) {
      report.termination = Termination::kMaxIterations;
      report.message = "reached the iteration limit (" + std::to_string(options.max_iterations) + ")" + floor_note() +
                       indefinite_note();
      break;
    }
    if (shift > 0) ++report.shifted_iterations;
    // Armijo backtracking on E; infinite energy (the membrane barrier) halves too. The
    // slack of 64 ulps of E accepts steps whose decrease is below E's rounding.
    t = Clock::now();
    const double slack = 64 * std::numeric_limits<double>::epsilon() * std::abs(energy);
    double alpha = 1.0;
    Path trial;
    bool evaluated = false;  // gradient, el and hessian already hold the trial's
    for (;;) {
      trial = *path;
      problem.Step(step, alpha, &trial);
      const double trial_energy = problem.Energy(trial);
      if (std::isfinite(trial_energy) && trial_energy <= energy + 1e-4 * alpha * slope + slack) break;
      // Near the minimum the predicted decrease (-slope / 2) can fall below what E
      // resolves (many steps K, tiny gradients): there E says nothing, and a full
      // Newton step is accepted if it reduces the EL residual instead.
      if (alpha == 1.0 && newton && std::isfinite(trial_energy) &&
          -slope < kUnresolvedDecrease * std::numeric_limits<double>::epsilon() * std::abs(energy)) {
        Eigen::VectorXd trial_gradient;
        double trial_el = 0.0;
        const double value = problem.Evaluate(trial, &trial_gradient, &trial_el, &hessian);
        if (trial_el < el) {
          energy = value;
          gradient.swap(trial_gradient);
          el = trial_el;
          evaluated = true;
          break;
        }
      }
      alpha *= 0.5;
      if (alpha < 1e-12) break;
    }
    report.seconds_line_search += SecondsSince(t);
    if (alpha < 1e-12) {
      report.termination =
          floor_rejections > 0 ? Termination::kRoundingFloorUnverified : Termination::kLineSearchFailed;
      report.message = "line search failed: no decrease along the Newton direction" + floor_note() + indefinite_note();
      break;
    }
    Path previous = std::move(*path);  // kept for a loose step that is taken back
    *path = std::move(trial);
    ++report.iterations;
    if (!evaluated) {
      t = Clock::now();
      // Where quadratic convergence (e_{k+1} = e_k^3 / e_{k-1}^2 from the last two EL
      // residuals) predicts the tolerance, the gradient comes first and the Hessian only
      // if it is still needed: the last iteration's Hessian would be wasted.
      // Where EL now falls at least kChordReduction-fold per step (the quadratic phase,
      // the iterates close), the next step may be a chord step: CG on the previous
      // iterate's H, still in `hessian`, instead of a new one. It converges linearly,
      // at about the rate of the last step, so it is taken (the gradient comes first
      // here too) if EL fell that much again and that rate predicts the tolerance with
      // a margin of kChordSafety. Its EL decides as always; never two chord steps in a
      // row. Faces, a transport rung's K = 4 diagonal: EL 0.62, 2.7e-3, 7.1e-7, then
      // 6.6e-10 from the chord step (1.4e-9 from Newton's).
      const std::vector<double>& history = report.el_history;
      const bool quadratic = newton && alpha == 1.0 && history.size() >= 2;
      const double last = history.back(), before = quadratic ? history[history.size() - 2] : 0.0;
      const bool predicted = quadratic && std::pow(last, 3) <= options.tolerance * std::pow(before, 2);
      const bool chord_possible =
          quadratic && system.block_preconditioned() && !chord_step && last <= kChordReduction * before;
      const bool gradient_first = predicted || chord_possible;
      energy = problem.Evaluate(*path, &gradient, &el, gradient_first ? nullptr : &hessian);
      const bool chord = chord_possible && el > options.tolerance && el <= kChordReduction * last &&
                         el * (el / last) <= options.tolerance / kChordSafety;
      if (gradient_first && el > options.tolerance && !chord)
        energy = problem.Evaluate(*path, &gradient, &el, &hessian);
      chord_step = chord;
      report.chord_iterations += chord;
      report.seconds_derivatives += SecondsSince(t);
    } else {
      chord_step = false;
    }
    // A Newton step from near the tolerance (1e3, as for the stall) solved to a loose
    // forcing that does not halve EL is taken back, and the rest of the solve forces CG
    // to kTightForcing. Where H is ill-conditioned (small bending weights: the soft
    // near-isometries), the error H^{-1} r of an inexact step lands in the soft modes
    // and moves the iterate far along them; from there even exact Newton steps are cut
    // by the line search, so tightening only from the iterate reached does not help.
    // Plate bent by 0.6, K = 4, eta = 1e-10 (tests/test_extremes.cc), the last solve
    // from EL 3.7e-10 (tolerance 1e-12) with forcing 0.1 (|g| / |g_0|, the loosest in a
    // warm start): a full step to EL 3.68e-10, then every step cut to 1e-7..1e-11 and
    // EL stuck at 1.2e-10 for 200 iterations. With the step taken back: EL 7.2e-14
    // after 3 iterations. Costs one evaluation, at most once per solve; not taken on the
    // faces' geodesic (same iterates and EL).
    if (pcg && newton && !cg.negative_curvature && !tight_forcing && step_forcing > kTightForcing &&
        report.el_history.back() <= 1e3 * tolerance && el > options.tolerance && el > 0.5 * report.el_history.back()) {
      char buffer[200];
      std::snprintf(buffer, sizeof(buffer), "taken back %3d  EL %.3e  (forcing %.3g, step %.3g): CG forced to %.0e",
                    report.iterations, el, step_forcing, alpha, kTightForcing);
      say(buffer);
      tight_forcing = true;
      *path = std::move(previous);
      t = Clock::now();
      energy = problem.Evaluate(*path, &gradient, &el, &hessian);
      report.seconds_derivatives += SecondsSince(t);
      last_solve_clean = false;  // fresh factors of this H
      chord_step = false;
      continue;
    }
    const bool near_tolerance = el <= 1e3 * tolerance;
    // Steps the line search shortened count too: near the tolerance, a Newton step
    // that must be cut while EL does not halve has met the rounding of E and EL, or an
    // ill-conditioned valley no step resolves better (plate bent by 0.6, K = 4,
    // eta = 1e-7 on an AMD EPYC: EL 4.47e-12 against a tolerance of 1e-12 while steps
    // were cut to 1e-11 for 190 iterations).
    stalled = newton && near_tolerance && el > 0.5 * best_el ? stalled + 1 : 0;
    best_el = std::min(best_el, el);
    char buffer[200];
    std::snprintf(buffer, sizeof(buffer), "%s %3d  E %.12g  EL %.3e  step %.3g  shift %.2g  cg %d  factorizations %d  (%.2f s)",
                  chord_now ? "chord " : newton ? "newton" : "gauss-newton", report.iterations, energy, el, alpha, shift,
                  report.cg_iterations, report.factorizations, SecondsSince(start));
    say(buffer);
  }
  report.el_residual = el;
  report.energy = energy;
  report.seconds_total = SecondsSince(start);
  char buffer[200];
  std::snprintf(buffer, sizeof(buffer),
                "newton: %d iterations (%d Gauss-Newton), %.2f s (derivatives %.2f, linear solves %.2f, line search %.2f)",
                report.iterations, report.gauss_newton_iterations, report.seconds_total, report.seconds_derivatives, report.seconds_factorization,
                report.seconds_line_search);
  say(buffer);
  return report;
}

}  // namespace internal
}  // namespace shellspace
