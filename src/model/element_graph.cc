#include "model/element_graph.h"

#include <algorithm>
#include <numeric>

namespace shellspace {
namespace internal {

ElementGraph::ElementGraph(const Topology& topology, const ActiveModel& model, VertexOrder order) {
  const int m = topology.num_vertices;
  triangles_.reserve(model.faces.size());
  for (int f : model.faces) triangles_.push_back({topology.faces(f, 0), topology.faces(f, 1), topology.faces(f, 2)});
  hinges_.reserve(model.hinges.size());
  for (int e : model.hinges) {
    const Hinge& h = topology.hinges[e];
    hinges_.push_back({h.i, h.j, h.k, h.l});
  }

  std::vector<std::vector<int>> lists(m);
  auto connect = [&lists](const int* v, int n) {
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) lists[v[a]].push_back(v[b]);
  };
  for (const auto& t : triangles_) connect(t.data(), 3);
  for (const auto& h : hinges_) connect(h.data(), 4);
  for (auto& list : lists) {
    std::sort(list.begin(), list.end());
    list.erase(std::unique(list.begin(), list.end()), list.end());
  }

  order_.clear();
  order_.reserve(m);
  if (order == VertexOrder::kIndex) {
    order_.resize(m);
    std::iota(order_.begin(), order_.end(), 0);
  } else {
    std::vector<char> seen(m, 0);
    for (int root = 0; root < m; ++root) {
      if (seen[root]) continue;
      seen[root] = 1;
      std::size_t head = order_.size();
      order_.push_back(root);
      for (; head < order_.size(); ++head)
        for (int u : lists[order_[head]])
          if (!seen[u]) seen[u] = 1, order_.push_back(u);
    }
  }
  rank_.assign(m, 0);
  for (int i = 0; i < m; ++i) rank_[order_[i]] = i;
  const auto by_rank = [this](int a, int b) { return rank_[a] < rank_[b]; };
  if (order != VertexOrder::kIndex)
    for (auto& list : lists) std::sort(list.begin(), list.end(), by_rank);

  start_.assign(m + 1, 0);
  for (int v = 0; v < m; ++v) start_[v + 1] = start_[v] + static_cast<int>(lists[v].size());
  neighbours_.reserve(start_[m]);
  for (const auto& list : lists) neighbours_.insert(neighbours_.end(), list.begin(), list.end());

  triangle_slots_.resize(triangles_.size());
  for (std::size_t e = 0; e < triangles_.size(); ++e)
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q) triangle_slots_[e][3 * p + q] = FindSlot(triangles_[e][p], triangles_[e][q]);
  hinge_slots_.resize(hinges_.size());
  for (std::size_t e = 0; e < hinges_.size(); ++e)
    for (int p = 0; p < 4; ++p)
      for (int q = 0; q < 4; ++q) hinge_slots_[e][4 * p + q] = FindSlot(hinges_[e][p], hinges_[e][q]);
}

int ElementGraph::FindSlot(int v, int u) const {
  const auto first = neighbours_.begin() + start_[v], last = neighbours_.begin() + start_[v + 1];
  const auto it = std::lower_bound(first, last, u, [this](int a, int b) { return rank_[a] < rank_[b]; });
  return it != last && *it == u ? static_cast<int>(it - first) : -1;
}

ElementPartition PartitionElements(const ElementGraph& graph, int num_threads, ElementListOrder list_order) {
  const int m = graph.num_vertices();
  const int threads = std::max(1, std::min(num_threads, m));
  ElementPartition partition;
  partition.owner.assign(m, 0);
  for (int i = 0; i < m; ++i)
    partition.owner[graph.order()[i]] = static_cast<int>(static_cast<long long>(i) * threads / m);
  // Elements to the lists of the threads owning one of their vertices.
  auto distribute = [&](const auto& elements, std::vector<std::vector<int>>* lists) {
    const int count = static_cast<int>(elements.size());
    const int n = static_cast<int>(elements.empty() ? 0 : elements[0].size());
    lists->assign(threads, {});
    std::vector<int> first(count, m);
    for (int i = 0; i < count; ++i) {
      int owners[4];
      for (int a = 0; a < n; ++a)
        owners[a] = partition.owner[elements[i][a]], first[i] = std::min(first[i], graph.rank(elements[i][a]));
      std::sort(owners, owners + n);
      for (int a = 0; a < n; ++a)
        if (a == 0 || owners[a] != owners[a - 1]) (*lists)[owners[a]].push_back(i);
    }
    if (list_order == ElementListOrder::kByFirstVertex)
      for (auto& list : *lists)
        std::stable_sort(list.begin(), list.end(), [&first](int a, int b) { return first[a] < first[b]; });
  };
  distribute(graph.triangles(), &partition.triangles);
  distribute(graph.hinges(), &partition.hinges);
  return partition;
}

}  // namespace internal
}  // namespace shellspace
