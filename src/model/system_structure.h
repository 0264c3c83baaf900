// Internal: the extrapolation system's layout for one topology: the element graph
// (model/element_graph.h, vertices by index) whose 3 x 3 blocks, one per entry, hold
// the Jacobian M, the layout of the stored element results, the list that gathers F
// from them and the owner-computes addition of the element matrices into the blocks.
//
// Conventions: vertex a's F entries are 3a .. 3a + 2; block k of M is 3 x 3
// row-major (dF_a / dy_b) for the graph's entry k = neighbour_begin(a) + slot,
// b = neighbour(a, slot) (row a's columns ascending). Cost: building is linear in
// the number of element vertex pairs plus a sort per row; gathering is linear in
// the element results.
#ifndef SHELLSPACE_SRC_MODEL_SYSTEM_STRUCTURE_H_
#define SHELLSPACE_SRC_MODEL_SYSTEM_STRUCTURE_H_

#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "core/parallel.h"
#include "derivatives/mixed_derivatives.h"
#include "model/element_graph.h"
#include "model/model_reduction.h"
#include "shellspace/topology.h"

namespace shellspace {
namespace internal {

class SystemStructure {
 public:
  // The elements of `model` (model_reduction.h): with fixed vertices only those that
  // touch a free vertex, whose F rows and M blocks are then exact for the free
  // vertices (the fixed ones' rows, reaction forces, are left incomplete and unused).
  SystemStructure(const Topology& topology, const ActiveModel& model);

  const ElementGraph& graph() const { return graph_; }
  int num_vertices() const { return graph_.num_vertices(); }
  int num_blocks() const { return graph_.num_entries(); }
  std::size_t element_f_size() const { return hinge_f_base_ + kHingeF * graph_.hinges().size(); }
  std::size_t element_m_size() const { return hinge_m_base_ + kHingeM * graph_.hinges().size(); }
  std::size_t hinge_f_base() const { return hinge_f_base_; }
  std::size_t hinge_m_base() const { return hinge_m_base_; }

  // F = constant + sum of the element gradients gathered per vertex.
  void GatherResidual(int num_threads, const Eigen::VectorXd& constant, const std::vector<double>& element_f,
                      Eigen::VectorXd* residual) const;

  // Adds element matrices to the 3 x 3 blocks of M (row-major, 9 per block), owner
  // computes over `partition` (PartitionElements of graph(), lists kAsListed): thread t
  // adds, in element order, the owned rows of the elements in its lists. The sums are
  // thus the same, bit for bit, for any number of threads. triangle(t, e, buffer) and
  // hinge(t, e, buffer) give the element's (3 kV)^2 row-major matrix (row i: undeformed
  // vertex i; column j: deformed vertex j), stored or computed into `buffer` (kHingeM
  // doubles); an element straddling two threads is asked for by both.
  template <typename TriangleMatrix, typename HingeMatrix>
  void AddElementBlocks(const ElementPartition& partition, const TriangleMatrix& triangle, const HingeMatrix& hinge,
                        std::vector<double>* blocks) const {
    RunOnThreads(partition.num_threads(), [&](int t) {
      auto owned = [&partition, t](int v) { return partition.owner[v] == t; };
      // Adds rows 3i.. of the element matrix, column vertex j, to their block.
      auto add = [blocks](int block, const double* source, int stride) {
        double* b = blocks->data() + 9 * static_cast<std::size_t>(block);
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) b[3 * r + c] += source[r * stride + c];
      };
      double buffer[kHingeM];
      for (int e : partition.triangles[t]) {
        const auto& v = graph_.triangles()[e];
        const auto& slots = graph_.triangle_slots(e);
        const double* element = triangle(t, static_cast<std::size_t>(e), buffer);
        for (int i = 0; i < 3; ++i)
          if (owned(v[i]))
            for (int j = 0; j < 3; ++j)
              add(graph_.neighbour_begin(v[i]) + slots[3 * i + j], element + 3 * i * 9 + 3 * j, 9);
      }
      for (int e : partition.hinges[t]) {
        const auto& v = graph_.hinges()[e];
        const auto& slots = graph_.hinge_slots(e);
        const double* element = hinge(t, static_cast<std::size_t>(e), buffer);
        for (int i = 0; i < 4; ++i)
          if (owned(v[i]))
            for (int j = 0; j < 4; ++j)
              add(graph_.neighbour_begin(v[i]) + slots[4 * i + j], element + 3 * i * 12 + 3 * j, 12);
      }
    });
  }

 private:
  // fn(vertex, offset of its 3 gradient entries) for every vertex of every element.
  template <typename Fn>
  void ForEachElementVertex(const Fn& fn) const {
    const auto& triangles = graph_.triangles();
    const auto& hinges = graph_.hinges();
    for (std::size_t e = 0; e < triangles.size(); ++e)
      for (int i = 0; i < 3; ++i) fn(triangles[e][i], kTriangleF * e + 3 * i);
    for (std::size_t e = 0; e < hinges.size(); ++e)
      for (int i = 0; i < 4; ++i) fn(hinges[e][i], hinge_f_base_ + kHingeF * e + 3 * i);
  }
  ElementGraph graph_;
  std::size_t hinge_f_base_ = 0, hinge_m_base_ = 0;
  std::vector<int> f_start_;
  std::vector<std::size_t> f_source_;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_MODEL_SYSTEM_STRUCTURE_H_
