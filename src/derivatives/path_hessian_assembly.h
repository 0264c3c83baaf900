// Internal: the reduced Hessian of a path energy over the inner shapes s_1 .. s_{K-1},
// assembled from element derivatives.
//
// Pattern: columns in reduced order (inner shape k, vertex in the graph's order, DOF
// j); the rows of a column are the neighbours' DOFs in the previous shape, then in the
// same shape up to the diagonal (upper triangle, block-tridiagonal over the shapes,
// each block with the element graph's vertex adjacency). Scatter adds one element's
// gradient (in full coordinates) and Hessian (mapped through the DOF bases) without
// searching: a table gives each block's position in the compressed columns. Building
// costs O(K nnz); Scatter O(element size^2).
#ifndef SHELLSPACE_SRC_DERIVATIVES_PATH_HESSIAN_ASSEMBLY_H_
#define SHELLSPACE_SRC_DERIVATIVES_PATH_HESSIAN_ASSEMBLY_H_

#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "shellspace/gauge.h"
#include "model/element_graph.h"

namespace shellspace {
namespace internal {

// Where Scatter adds, for one thread of an owner-computes partition (element_graph.h).
struct PathScatterTarget {
  int thread = 0;
  const std::vector<int>* owner = nullptr;  // the partition's vertex owners
  // The full-coordinate gradient of the inner shapes (entry 3 ((k - 1) m + v) + c) and
  // the sums of the absolute element contributions to each entry.
  double* gradient = nullptr;
  double* magnitude = nullptr;
  double* values = nullptr;  // the Hessian's values in pattern(), or null
};

class PathHessianAssembly {
 public:
  // `dofs[k - 1]`: the DOFs of inner shape k, their offsets numbered in the graph's
  // vertex order; shape k's unknowns start at shape_offset[k]. Keeps no reference.
  PathHessianAssembly(const ElementGraph& graph, int num_steps, const std::vector<VertexDofs>& dofs,
                      const std::vector<int>& shape_offset, int num_unknowns);

  // The pattern (values zero) the Hessian is assembled into.
  const Eigen::SparseMatrix<double>& pattern() const { return pattern_; }

  // Adds one element of segment `step` (shapes step - 1, step), its vertices and slots
  // as in the graph, gradient and Hessian in local order (element_evaluation.h; the
  // Hessian column-major, leading dimension `ld`), where target.thread owns the
  // vertex: the gradient of owned vertices and the Hessian columns of owned nodes (the
  // lower triangle comes from the transposed pair). The end shapes' entries are dropped.
  // `dofs` as at construction (the bases may have changed since).
  template <int kNumVertices>
  void Scatter(const std::vector<VertexDofs>& dofs, const PathScatterTarget& target, int step,
               const std::array<int, kNumVertices>& vertices,
               const std::array<int, kNumVertices * kNumVertices>& slots, const double* gradient,
               const double* hessian, int ld) const;

 private:
  int num_vertices_, num_steps_;
  // position_[k][v][2 * slot + rel][j]: position in the CSC values of the first row of
  // node (k - rel, neighbour(v, slot)) in column j of node (k, v), or -1 if that
  // block is not stored (lower triangle or no DOFs). rel 0: same shape, 1: previous.
  std::vector<std::vector<std::vector<std::array<int, 3>>>> position_;
  Eigen::SparseMatrix<double> pattern_;
};

template <int n>
void PathHessianAssembly::Scatter(const std::vector<VertexDofs>& dofs, const PathScatterTarget& target, int step,
                                  const std::array<int, n>& vertices, const std::array<int, n * n>& slots,
                                  const double* gradient, const double* hessian, int ld) const {
  const int m = num_vertices_;
  const int thread = target.thread;
  const std::vector<int>& owner = *target.owner;
  double* values = target.values;
  // Local node a: shape step - 1 (a < n) or step (a >= n), vertex vertices[a % n].
  auto shape_of = [step](int a) { return a < n ? step - 1 : step; };
  auto inner = [this](int shape) { return shape >= 1 && shape < num_steps_; };
  for (int a = 0; a < 2 * n; ++a) {
    const int sa = shape_of(a), va = vertices[a % n];
    if (!inner(sa)) continue;
    if (owner[va] == thread) {
      const Eigen::Index index = 3 * (static_cast<Eigen::Index>(sa - 1) * m + va);
      double* g = target.gradient + index;
      double* magnitude = target.magnitude + index;
      for (int c = 0; c < 3; ++c) g[c] += gradient[3 * a + c], magnitude[c] += std::abs(gradient[3 * a + c]);
    }
    if (!values) continue;
    const VertexDofs& da = dofs[sa - 1];
    if (da.dims[va] == 0) continue;
    for (int b = 0; b < 2 * n; ++b) {
      const int sb = shape_of(b), vb = vertices[b % n];
      const int rel = sb - sa;
      if (!inner(sb) || rel < 0 || owner[vb] != thread) continue;  // the lower triangle comes from (b, a)
      const std::array<int, 3>& pos = position_[sb][vb][2 * slots[(b % n) * n + (a % n)] + rel];
      if (pos[0] < 0) continue;
      const VertexDofs& db = dofs[sb - 1];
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

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_DERIVATIVES_PATH_HESSIAN_ASSEMBLY_H_
