#include "model/system_structure.h"

namespace shellspace {
namespace internal {

SystemStructure::SystemStructure(const Topology& topology, const ActiveModel& model)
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

void SystemStructure::GatherResidual(int num_threads, const Eigen::VectorXd& constant,
                                     const std::vector<double>& element_f, Eigen::VectorXd* residual) const {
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

}  // namespace internal
}  // namespace shellspace
