#include "model/system_structure.h"

namespace shellspace {
namespace internal {

SystemStructure::SystemStructure(const Topology& topology, const ActiveModel& model)
    : graph_(topology, model, VertexOrder::kIndex),
      hinge_f_base_(kTriangleF * graph_.triangles().size()),
      hinge_m_base_(kTriangleM * graph_.triangles().size()) {
  const int m = num_vertices();
  // The F gather list, by counting sort (sources per vertex, in element order).
  f_start_.assign(m + 1, 0);
  ForEachElementVertex([this](int a, std::size_t) { ++f_start_[a + 1]; });
  for (int a = 0; a < m; ++a) f_start_[a + 1] += f_start_[a];
  f_source_.resize(f_start_.back());
  std::vector<int> f_fill(f_start_.begin(), f_start_.end() - 1);
  ForEachElementVertex([&](int a, std::size_t f_offset) { f_source_[f_fill[a]++] = f_offset; });
}

void SystemStructure::GatherResidual(int num_threads, const Eigen::VectorXd& constant,
                                     const std::vector<double>& element_f, Eigen::VectorXd* residual) const {
  ParallelFor(num_threads, num_vertices(), [&](int, int begin, int end) {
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

}  // namespace internal
}  // namespace shellspace
