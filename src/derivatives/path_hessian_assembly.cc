#include "derivatives/path_hessian_assembly.h"

#include <algorithm>

namespace shellspace {
namespace internal {

PathHessianAssembly::PathHessianAssembly(const ElementGraph& graph, int num_steps, const std::vector<VertexDofs>& dofs,
                                         const std::vector<int>& shape_offset, int num_unknowns)
    : num_vertices_(graph.num_vertices()), num_steps_(num_steps) {
  const int m = num_vertices_;
  std::vector<int> outer(num_unknowns + 1, 0);
  std::vector<int> inner;
  position_.assign(num_steps_, {});
  for (int k = 1; k < num_steps_; ++k) {
    const VertexDofs& d = dofs[k - 1];
    position_[k].assign(m, {});
    for (int v : graph.order()) {
      const int slots = graph.num_neighbours(v);
      position_[k][v].assign(2 * slots, {-1, -1, -1});
      for (int j = 0; j < d.dims[v]; ++j) {
        const int column = shape_offset[k] + d.offset[v] + j;
        if (k > 1) {
          const VertexDofs& p = dofs[k - 2];
          for (int s = 0; s < slots; ++s) {
            const int u = graph.neighbour(v, s);
            if (p.dims[u] == 0) continue;
            position_[k][v][2 * s + 1][j] = static_cast<int>(inner.size());
            for (int i = 0; i < p.dims[u]; ++i) inner.push_back(shape_offset[k - 1] + p.offset[u] + i);
          }
        }
        for (int s = 0; s < slots; ++s) {
          const int u = graph.neighbour(v, s);
          if (graph.rank(u) > graph.rank(v) || d.dims[u] == 0) continue;
          position_[k][v][2 * s][j] = static_cast<int>(inner.size());
          const int rows = u == v ? j + 1 : d.dims[u];
          for (int i = 0; i < rows; ++i) inner.push_back(shape_offset[k] + d.offset[u] + i);
        }
        outer[column + 1] = static_cast<int>(inner.size());
      }
    }
  }
  pattern_.resize(num_unknowns, num_unknowns);
  pattern_.resizeNonZeros(static_cast<Eigen::Index>(inner.size()));
  std::copy(outer.begin(), outer.end(), pattern_.outerIndexPtr());
  std::copy(inner.begin(), inner.end(), pattern_.innerIndexPtr());
  std::fill(pattern_.valuePtr(), pattern_.valuePtr() + inner.size(), 0.0);
}

}  // namespace internal
}  // namespace shellspace
