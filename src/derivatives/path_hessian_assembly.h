// Internal: the reduced Hessian of an energy over a graph of shapes (model/shape_graph.h;
// a path's inner shapes s_1 .. s_{K-1} are a chain), assembled from element derivatives.
//
// Pattern: columns in reduced order (free shape b, vertex in the element graph's order,
// DOF j); the rows of a column are the neighbours' DOFs in each adjacent block before b
// (ShapeGraph::lower_neighbours, ascending), then in the same block up to the diagonal
// (upper triangle; for a path block-tridiagonal over the shapes; each block with the
// element graph's vertex adjacency). Scatter adds one element's gradient (in full
// coordinates) and Hessian (mapped through the DOF bases) without searching: a table
// gives each block's position in the compressed columns. Building costs
// O(nnz); Scatter O(element size^2).
#ifndef SHELLSPACE_SRC_DERIVATIVES_PATH_HESSIAN_ASSEMBLY_H_
#define SHELLSPACE_SRC_DERIVATIVES_PATH_HESSIAN_ASSEMBLY_H_

#include <array>
#include <cmath>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "shellspace/gauge.h"
#include "model/element_graph.h"
#include "model/shape_graph.h"

namespace shellspace {
namespace internal {

// A square matrix's sparsity pattern without values: the column starts and row indices
// of its compressed columns (Eigen's layout). The Hessian's pattern is kept this way, so
// that no matrix of zeros the size of the Hessian stays allocated beside the Hessian.
struct SparsePattern {
  int size = 0;
  std::vector<int> outer;  // size + 1 column starts
  std::vector<int> inner;  // the row indices of each column, ascending
  Eigen::Index nonZeros() const { return static_cast<Eigen::Index>(inner.size()); }
  // Gives *matrix this pattern (compressed); its values are left to the caller.
  void Apply(Eigen::SparseMatrix<double>* matrix) const;
};

// Where Scatter adds, for one thread of an owner-computes partition (element_graph.h).
struct PathScatterTarget {
  int thread = 0;
  const std::vector<int>* owner = nullptr;  // the partition's vertex owners
  // The full-coordinate gradient of the free shapes (entry 3 (b m + v) + c) and
  // the sums of the absolute element contributions to each entry.
  double* gradient = nullptr;
  double* magnitude = nullptr;
  double* values = nullptr;  // the Hessian's values in pattern(), or null
};

class PathHessianAssembly {
 public:
  // `dofs[b]`: the DOFs of block b, their offsets numbered in the element graph's vertex
  // order; block b's unknowns start at block_offset[b]. Keeps no reference.
  PathHessianAssembly(const ElementGraph& graph, const ShapeGraph& shapes, const std::vector<VertexDofs>& dofs,
                      const std::vector<int>& block_offset, int num_unknowns);

  // The pattern the Hessian is assembled into.
  const SparsePattern& pattern() const { return pattern_; }

  // Adds one element of segment `segment` of the shape graph, its vertices and slots as
  // in the element graph, gradient and Hessian in local order (element_evaluation.h:
  // undeformed, then deformed; the Hessian column-major, leading dimension `ld`), where
  // target.thread owns the vertex: the gradient of owned vertices and the Hessian
  // columns of owned nodes (the lower triangle comes from the transposed pair). The
  // constant shapes' entries are dropped. `dofs` as at construction (the bases may have
  // changed since).
  template <int kNumVertices>
  void Scatter(const std::vector<VertexDofs>& dofs, const PathScatterTarget& target, int segment,
               const std::array<int, kNumVertices>& vertices,
               const std::array<int, kNumVertices * kNumVertices>& slots, const double* gradient,
               const double* hessian, int ld) const;

 private:
  // Where a segment's element lands: the blocks of its undeformed and deformed shapes
  // (-1: constant) and, where both are free, the index r >= 1 of the earlier one among
  // the later one's row blocks (1 + its position in lower_neighbours).
  struct SegmentBlocks {
    int undeformed, deformed, row;
  };
  int num_vertices_;
  std::vector<SegmentBlocks> segments_;
  // position_[b][v][(1 + L_b) slot + r][j] (L_b = lower_neighbours(b).size()): position
  // in the CSC values of the first row of node (row block r, neighbour(v, slot)) in
  // column j of node (b, v), or -1 if that block is not stored (lower triangle or no
  // DOFs). r = 0: block b itself; r >= 1: lower_neighbours(b)[r - 1].
  std::vector<std::vector<std::vector<std::array<int, 3>>>> position_;
  std::vector<int> stride_;  // 1 + L_b
  SparsePattern pattern_;
};

template <int n>
void PathHessianAssembly::Scatter(const std::vector<VertexDofs>& dofs, const PathScatterTarget& target, int segment,
                                  const std::array<int, n>& vertices, const std::array<int, n * n>& slots,
                                  const double* gradient, const double* hessian, int ld) const {
  const int m = num_vertices_;
  const int thread = target.thread;
  const std::vector<int>& owner = *target.owner;
  double* values = target.values;
  const SegmentBlocks& blocks = segments_[segment];
  // Local node a: the undeformed shape (a < n) or the deformed one (a >= n), vertex
  // vertices[a % n]; its block, or -1 where that shape is constant.
  auto block_of = [&blocks](int a) { return a < n ? blocks.undeformed : blocks.deformed; };
  for (int a = 0; a < 2 * n; ++a) {
    const int ba = block_of(a), va = vertices[a % n];
    if (ba < 0) continue;
    if (owner[va] == thread) {
      const Eigen::Index index = 3 * (static_cast<Eigen::Index>(ba) * m + va);
      double* g = target.gradient + index;
      double* magnitude = target.magnitude + index;
      for (int c = 0; c < 3; ++c) g[c] += gradient[3 * a + c], magnitude[c] += std::abs(gradient[3 * a + c]);
    }
    if (!values) continue;
    const VertexDofs& da = dofs[ba];
    if (da.dims[va] == 0) continue;
    for (int b = 0; b < 2 * n; ++b) {
      const int bb = block_of(b), vb = vertices[b % n];
      if (bb < ba || owner[vb] != thread) continue;  // the lower triangle comes from (b, a)
      const int row = bb == ba ? 0 : blocks.row;
      const std::array<int, 3>& pos = position_[bb][vb][stride_[bb] * slots[(b % n) * n + (a % n)] + row];
      if (pos[0] < 0) continue;
      const VertexDofs& db = dofs[bb];
      // The 3 x 3 block, column-major in the element Hessian with leading dimension ld.
      Eigen::Matrix3d block;
      for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) block(r, c) = hessian[(3 * b + c) * ld + 3 * a + r];
      const int rows = da.dims[va], cols = db.dims[vb];
      if (rows < 3 || cols < 3) block = da.basis[va].transpose() * block * db.basis[vb];
      const bool diagonal = bb == ba && va == vb;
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
