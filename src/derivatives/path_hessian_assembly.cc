#include "derivatives/path_hessian_assembly.h"

#include <algorithm>
#include <utility>

namespace shellspace {
namespace internal {

void SparsePattern::Apply(Eigen::SparseMatrix<double>* matrix) const {
  matrix->resize(size, size);
  matrix->resizeNonZeros(nonZeros());
  std::copy(outer.begin(), outer.end(), matrix->outerIndexPtr());
  std::copy(inner.begin(), inner.end(), matrix->innerIndexPtr());
}

PathHessianAssembly::PathHessianAssembly(const ElementGraph& graph, const ShapeGraph& shapes,
                                         const std::vector<VertexDofs>& dofs, const std::vector<int>& block_offset,
                                         int num_unknowns)
    : num_vertices_(graph.num_vertices()) {
  const int m = num_vertices_;
  const int num_blocks = shapes.num_blocks();
  for (const ShapeSegment& e : shapes.segments()) {
    SegmentBlocks s{shapes.block(e.undeformed), shapes.block(e.deformed), 0};
    if (s.undeformed >= 0 && s.deformed >= 0) {
      const std::vector<int>& lower = shapes.lower_neighbours(std::max(s.undeformed, s.deformed));
      s.row = 1 + static_cast<int>(std::lower_bound(lower.begin(), lower.end(), std::min(s.undeformed, s.deformed)) -
                                   lower.begin());
    }
    segments_.push_back(s);
  }
  std::vector<int> outer(num_unknowns + 1, 0);
  std::vector<int> inner;
  position_.assign(num_blocks, {});
  stride_.assign(num_blocks, 1);
  for (int b = 0; b < num_blocks; ++b) {
    const VertexDofs& d = dofs[b];
    const std::vector<int>& lower = shapes.lower_neighbours(b);
    const int stride = stride_[b] = 1 + static_cast<int>(lower.size());
    position_[b].assign(m, {});
    for (int v : graph.order()) {
      const int slots = graph.num_neighbours(v);
      position_[b][v].assign(stride * slots, {-1, -1, -1});
      for (int j = 0; j < d.dims[v]; ++j) {
        const int column = block_offset[b] + d.offset[v] + j;
        for (int r = 1; r < stride; ++r) {
          const int p = lower[r - 1];
          const VertexDofs& dp = dofs[p];
          for (int s = 0; s < slots; ++s) {
            const int u = graph.neighbour(v, s);
            if (dp.dims[u] == 0) continue;
            position_[b][v][stride * s + r][j] = static_cast<int>(inner.size());
            for (int i = 0; i < dp.dims[u]; ++i) inner.push_back(block_offset[p] + dp.offset[u] + i);
          }
        }
        for (int s = 0; s < slots; ++s) {
          const int u = graph.neighbour(v, s);
          if (graph.rank(u) > graph.rank(v) || d.dims[u] == 0) continue;
          position_[b][v][stride * s][j] = static_cast<int>(inner.size());
          const int rows = u == v ? j + 1 : d.dims[u];
          for (int i = 0; i < rows; ++i) inner.push_back(block_offset[b] + d.offset[u] + i);
        }
        outer[column + 1] = static_cast<int>(inner.size());
      }
    }
  }
  inner.shrink_to_fit();  // (grown by push_back)
  pattern_.size = num_unknowns;
  pattern_.outer = std::move(outer);
  pattern_.inner = std::move(inner);
}

}  // namespace internal
}  // namespace shellspace
