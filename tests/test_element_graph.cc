// The element graph (src/model/element_graph.h): neighbour lists, slot tables and
// slot lookup against the elements, the breadth-first order as a permutation with
// neighbours close in rank, and the owner-computes partition (every element with an
// owned vertex, each list in the requested order).
#include "model/element_graph.h"

#include <algorithm>
#include <numeric>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "shellspace/procedural.h"
#include "shellspace/topology.h"
#include "model/model_reduction.h"

namespace shellspace {
namespace {

using internal::ElementGraph;
using internal::ElementListOrder;
using internal::ElementPartition;
using internal::VertexOrder;

Topology PlateTopology() {
  const TriangleMesh plate = MakePlate(7, 5);
  return Topology::FromFaces(plate.faces, plate.vertices.rows());
}

// The neighbours of v: the vertices of the elements containing v.
std::set<int> ExpectedNeighbours(const ElementGraph& graph, int v) {
  std::set<int> n;
  auto add = [&](const auto& elements) {
    for (const auto& e : elements)
      if (std::find(e.begin(), e.end(), v) != e.end()) n.insert(e.begin(), e.end());
  };
  add(graph.triangles());
  add(graph.hinges());
  return n;
}

void ExpectConsistent(const ElementGraph& graph) {
  const int m = graph.num_vertices();
  // The order is a permutation and rank its inverse.
  std::vector<int> sorted = graph.order();
  std::sort(sorted.begin(), sorted.end());
  std::vector<int> identity(m);
  std::iota(identity.begin(), identity.end(), 0);
  EXPECT_EQ(sorted, identity);
  for (int i = 0; i < m; ++i) EXPECT_EQ(graph.rank(graph.order()[i]), i);
  int entries = 0;
  for (int v = 0; v < m; ++v) {
    EXPECT_EQ(graph.neighbour_begin(v), entries);
    entries += graph.num_neighbours(v);
    std::set<int> listed;
    for (int s = 0; s < graph.num_neighbours(v); ++s) {
      listed.insert(graph.neighbour(v, s));
      if (s > 0) EXPECT_LT(graph.rank(graph.neighbour(v, s - 1)), graph.rank(graph.neighbour(v, s)));
    }
    EXPECT_EQ(listed, ExpectedNeighbours(graph, v)) << "vertex " << v;
    // FindSlot inverts neighbour(v, .) and returns -1 off the list.
    for (int u = 0; u < m; ++u) {
      const int slot = graph.FindSlot(v, u);
      if (listed.count(u))
        EXPECT_EQ(graph.neighbour(v, slot), u);
      else
        EXPECT_EQ(slot, -1) << "vertex " << v << ", non-neighbour " << u;
    }
  }
  EXPECT_EQ(graph.num_entries(), entries);
  for (std::size_t e = 0; e < graph.triangles().size(); ++e)
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q)
        EXPECT_EQ(graph.neighbour(graph.triangles()[e][p], graph.triangle_slots(e)[3 * p + q]), graph.triangles()[e][q]);
  for (std::size_t e = 0; e < graph.hinges().size(); ++e)
    for (int p = 0; p < 4; ++p)
      for (int q = 0; q < 4; ++q)
        EXPECT_EQ(graph.neighbour(graph.hinges()[e][p], graph.hinge_slots(e)[4 * p + q]), graph.hinges()[e][q]);
}

TEST(ElementGraph, NeighboursAndSlotsMatchTheElementsInEitherOrder) {
  const Topology topology = PlateTopology();
  const internal::ActiveModel model = internal::FindActiveModel(topology, {}, true, true, false);
  for (VertexOrder order : {VertexOrder::kIndex, VertexOrder::kBreadthFirst}) {
    const ElementGraph graph(topology, model, order);
    EXPECT_EQ(graph.triangles().size(), model.faces.size());
    EXPECT_EQ(graph.hinges().size(), model.hinges.size());
    ExpectConsistent(graph);
  }
  const ElementGraph by_index(topology, model, VertexOrder::kIndex);
  for (int i = 0; i < by_index.num_vertices(); ++i) EXPECT_EQ(by_index.order()[i], i);
}

TEST(ElementGraph, BreadthFirstOrderKeepsNeighboursCloseOnAShuffledMesh) {
  // A plate numbered in a scrambled order: by index, neighbours are far apart; the
  // breadth-first order brings every element's vertices within a few rows.
  const TriangleMesh plate = MakePlate(20, 20);
  const int m = static_cast<int>(plate.vertices.rows());
  std::vector<int> scramble(m);
  for (int v = 0; v < m; ++v) scramble[v] = static_cast<int>((static_cast<long long>(v) * 173) % m);
  Faces faces = plate.faces;
  for (int f = 0; f < faces.rows(); ++f)
    for (int c = 0; c < 3; ++c) faces(f, c) = scramble[faces(f, c)];
  const Topology topology = Topology::FromFaces(faces, m);
  const internal::ActiveModel model = internal::FindActiveModel(topology, {}, true, true, false);
  auto max_spread = [&](const ElementGraph& graph) {
    int spread = 0;
    for (const auto& t : graph.triangles())
      spread = std::max({spread, std::abs(graph.rank(t[0]) - graph.rank(t[1])), std::abs(graph.rank(t[1]) - graph.rank(t[2])),
                         std::abs(graph.rank(t[0]) - graph.rank(t[2]))});
    return spread;
  };
  const ElementGraph breadth_first(topology, model, VertexOrder::kBreadthFirst);
  ExpectConsistent(breadth_first);
  EXPECT_LE(max_spread(breadth_first), 3 * 21);
  EXPECT_GT(max_spread(ElementGraph(topology, model, VertexOrder::kIndex)), m / 2);
}

TEST(ElementPartition, EachThreadListsTheElementsTouchingItsVertices) {
  const Topology topology = PlateTopology();
  const internal::ActiveModel model = internal::FindActiveModel(topology, {}, true, true, false);
  const ElementGraph graph(topology, model, VertexOrder::kBreadthFirst);
  const int m = graph.num_vertices();
  for (int threads : {1, 2, 3, 1000}) {
    for (ElementListOrder list_order : {ElementListOrder::kAsListed, ElementListOrder::kByFirstVertex}) {
      const ElementPartition partition = internal::PartitionElements(graph, threads, list_order);
      const int t_count = std::min(threads, m);
      ASSERT_EQ(partition.num_threads(), t_count);
      // Owners: contiguous runs of the order, non-decreasing.
      for (int i = 1; i < m; ++i) EXPECT_LE(partition.owner[graph.order()[i - 1]], partition.owner[graph.order()[i]]);
      auto check = [&](const auto& elements, const std::vector<std::vector<int>>& lists) {
        for (int t = 0; t < t_count; ++t) {
          std::vector<int> expected;
          for (int e = 0; e < static_cast<int>(elements.size()); ++e)
            if (std::any_of(elements[e].begin(), elements[e].end(), [&](int v) { return partition.owner[v] == t; }))
              expected.push_back(e);
          std::vector<int> listed = lists[t];
          if (list_order == ElementListOrder::kAsListed) {
            EXPECT_EQ(listed, expected);
          } else {
            auto first = [&](int e) {
              int r = m;
              for (int v : elements[e]) r = std::min(r, graph.rank(v));
              return r;
            };
            for (std::size_t i = 1; i < listed.size(); ++i) {
              EXPECT_LE(first(listed[i - 1]), first(listed[i]));
              if (first(listed[i - 1]) == first(listed[i])) EXPECT_LT(listed[i - 1], listed[i]);
            }
            std::sort(listed.begin(), listed.end());
            EXPECT_EQ(listed, expected);
          }
        }
      };
      check(graph.triangles(), partition.triangles);
      check(graph.hinges(), partition.hinges);
    }
  }
}

}  // namespace
}  // namespace shellspace
