// Internal: the vertex graph of a model's elements, the block pattern every sparse
// operator over the vertices shares, a vertex order, and the owner-computes partition
// of the elements among threads.
//
// Two vertices are neighbours where they share a kept triangle or hinge; each vertex
// is its own neighbour. The neighbour lists are the rows of the 3 x 3 block pattern of
// a Hessian or Jacobian over the vertices (entries [neighbour_begin(v),
// neighbour_begin(v + 1)) of row v), and the slot tables give, for each element vertex
// pair (p, q), the position of vertex q in vertex p's list, so that element matrices
// are added without searching. Building costs O(sum of element sizes squared) plus a
// sort per row.
#ifndef SHELLSPACE_SRC_MODEL_ELEMENT_GRAPH_H_
#define SHELLSPACE_SRC_MODEL_ELEMENT_GRAPH_H_

#include <array>
#include <cstddef>
#include <vector>

#include "shellspace/topology.h"
#include "model/model_reduction.h"

namespace shellspace {
namespace internal {

// The vertex order of the neighbour lists (and of the partition).
enum class VertexOrder {
  // By vertex index.
  kIndex,
  // Breadth-first over the element adjacency from the lowest-index unvisited vertex:
  // meshes come numbered in any order, and following this order neighbouring elements
  // touch neighbouring rows, which keeps an assembly's writes in cache.
  kBreadthFirst,
};

class ElementGraph {
 public:
  // The elements kept by `model` (triangles: topology.faces rows; hinges: (i, j, k, l)
  // of topology.hinges), in the model's order.
  ElementGraph(const Topology& topology, const ActiveModel& model, VertexOrder order);

  int num_vertices() const { return static_cast<int>(rank_.size()); }
  const std::vector<std::array<int, 3>>& triangles() const { return triangles_; }
  const std::vector<std::array<int, 4>>& hinges() const { return hinges_; }

  // order()[i]: the vertex of rank i; rank(v) its inverse.
  const std::vector<int>& order() const { return order_; }
  int rank(int v) const { return rank_[v]; }

  // The neighbours of v, sorted by rank: neighbour(v, s) for slots s in
  // [0, num_neighbours(v)), stored as entries neighbour_begin(v) + s of one list of
  // num_entries() (the blocks of the pattern, row by row).
  int neighbour_begin(int v) const { return start_[v]; }
  int num_neighbours(int v) const { return start_[v + 1] - start_[v]; }
  int neighbour(int v, int slot) const { return neighbours_[start_[v] + slot]; }
  int num_entries() const { return static_cast<int>(neighbours_.size()); }
  // The slot of u in v's list, or -1 if u is not a neighbour of v. O(log
  // num_neighbours(v)).
  int FindSlot(int v, int u) const;

  // The slot of element vertex q in the neighbour list of element vertex p, at
  // [n p + q] (n = 3 for triangles, 4 for hinges).
  const std::array<int, 9>& triangle_slots(std::size_t e) const { return triangle_slots_[e]; }
  const std::array<int, 16>& hinge_slots(std::size_t e) const { return hinge_slots_[e]; }

 private:
  std::vector<std::array<int, 3>> triangles_;
  std::vector<std::array<int, 4>> hinges_;
  std::vector<int> order_, rank_;
  std::vector<int> start_, neighbours_;
  std::vector<std::array<int, 9>> triangle_slots_;
  std::vector<std::array<int, 16>> hinge_slots_;
};

// Owner computes: thread t owns the vertices of ranks [m t / T, m (t + 1) / T) (a
// contiguous run of the graph's order: with the breadth-first order, regions with short
// boundaries) and evaluates every element that touches an owned vertex, writing only
// the owned vertices' rows. Threads write disjoint rows straight into one output, and
// the sums do not depend on T; elements on a boundary are evaluated by each of their
// owners.
struct ElementPartition {
  std::vector<int> owner;  // owner[v]: the thread owning vertex v
  // Per thread, indices into the graph's triangles() and hinges().
  std::vector<std::vector<int>> triangles, hinges;
  int num_threads() const { return static_cast<int>(triangles.size()); }
};

// The order of each thread's element lists.
enum class ElementListOrder {
  kAsListed,          // the graph's element order
  kByFirstVertex,     // by the lowest rank among the element's vertices (ties: as listed)
};

// The partition among T = max(1, min(num_threads, num_vertices)) threads.
ElementPartition PartitionElements(const ElementGraph& graph, int num_threads, ElementListOrder list_order);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_MODEL_ELEMENT_GRAPH_H_
