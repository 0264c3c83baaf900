// Internal: the sparsity structure of the extrapolation system's Jacobian M for one topology: a 3 x 3 block for every
// ordered pair of vertices (a, b) that share a triangle or (if bending) a hinge, and
// the lists that gather F and the blocks from the stored element results.
//
// Conventions: vertex a's F entries are 3a .. 3a + 2; block k of M is 3 x 3
// row-major (dF_a / dy_b), row a's blocks are row_start(a) .. row_start(a + 1) - 1 with
// ascending columns b = block_col(k). Cost: building is linear in the number of
// element vertex pairs; gathering is linear in the element results.
#ifndef SHELLSPACE_SRC_MODEL_SYSTEM_STRUCTURE_H_
#define SHELLSPACE_SRC_MODEL_SYSTEM_STRUCTURE_H_

#include <algorithm>
#include <array>
#include <cstddef>
#include <vector>

#include <Eigen/Core>

#include "core/parallel.h"
#include "derivatives/mixed_derivatives.h"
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

  int num_vertices() const { return num_vertices_; }
  int num_blocks() const { return static_cast<int>(block_col_.size()); }
  const std::vector<std::array<int, 3>>& triangles() const { return triangles_; }
  const std::vector<std::array<int, 4>>& hinges() const { return hinges_; }
  std::size_t element_f_size() const { return hinge_f_base_ + kHingeF * hinges_.size(); }
  std::size_t element_m_size() const { return hinge_m_base_ + kHingeM * hinges_.size(); }
  std::size_t hinge_f_base() const { return hinge_f_base_; }
  std::size_t hinge_m_base() const { return hinge_m_base_; }
  int row_start(int a) const { return row_start_[a]; }
  // The block of element vertex pair (i, j) (i: row, undeformed; j: column, deformed)
  // of triangle e or hinge e.
  int triangle_block(std::size_t e, int i, int j) const { return pair_block_[9 * e + 3 * i + j]; }
  int hinge_block(std::size_t e, int i, int j) const { return pair_block_[9 * triangles_.size() + 16 * e + 4 * i + j]; }
  int block_col(int block) const { return block_col_[block]; }
  // The index of block (a, b), or -1 if a and b share no element.
  int BlockIndex(int a, int b) const {
    const auto first = block_col_.begin() + row_start_[a], last = block_col_.begin() + row_start_[a + 1];
    const auto it = std::lower_bound(first, last, b);
    return it != last && *it == b ? static_cast<int>(it - block_col_.begin()) : -1;
  }

  // F = constant + sum of the element gradients gathered per vertex.
  void GatherResidual(int num_threads, const Eigen::VectorXd& constant, const std::vector<double>& element_f,
                      Eigen::VectorXd* residual) const;

  // Adds element matrices to the 3 x 3 blocks of M (row-major, 9 per block), owner
  // computes: thread t of min(num_threads, m / 128) owns the rows of vertices
  // [m t / T, m (t + 1) / T) and adds, in element order, the owned rows of every
  // element with an owned vertex. The sums are thus the same, bit for bit, for any
  // number of threads. triangle(t, e, buffer) and hinge(t, e, buffer) give the element's
  // (3 kV)^2 row-major matrix (row i: undeformed vertex i; column j: deformed vertex j),
  // stored or computed into `buffer` (kHingeM doubles); an element straddling two
  // threads is asked for by both.
  template <typename TriangleMatrix, typename HingeMatrix>
  void AddElementBlocks(int num_threads, const TriangleMatrix& triangle, const HingeMatrix& hinge,
                        std::vector<double>* blocks) const {
    const int m = num_vertices_;
    const int threads = std::max(1, std::min(num_threads, m / 128));
    RunOnThreads(threads, [&](int t) {
      const int begin = static_cast<int>(static_cast<long long>(m) * t / threads);
      const int end = static_cast<int>(static_cast<long long>(m) * (t + 1) / threads);
      auto owned = [begin, end](int v) { return v >= begin && v < end; };
      // Adds rows 3i.. of the element matrix, column vertex j, to their block.
      auto add = [blocks](int block, const double* source, int stride) {
        double* b = blocks->data() + 9 * static_cast<std::size_t>(block);
        for (int r = 0; r < 3; ++r)
          for (int c = 0; c < 3; ++c) b[3 * r + c] += source[r * stride + c];
      };
      double buffer[kHingeM];
      for (std::size_t e = 0; e < triangles_.size(); ++e) {
        const auto& v = triangles_[e];
        if (!owned(v[0]) && !owned(v[1]) && !owned(v[2])) continue;
        const double* element = triangle(t, e, buffer);
        for (int i = 0; i < 3; ++i)
          if (owned(v[i]))
            for (int j = 0; j < 3; ++j) add(triangle_block(e, i, j), element + 3 * i * 9 + 3 * j, 9);
      }
      for (std::size_t e = 0; e < hinges_.size(); ++e) {
        const auto& v = hinges_[e];
        if (!owned(v[0]) && !owned(v[1]) && !owned(v[2]) && !owned(v[3])) continue;
        const double* element = hinge(t, e, buffer);
        for (int i = 0; i < 4; ++i)
          if (owned(v[i]))
            for (int j = 0; j < 4; ++j) add(hinge_block(e, i, j), element + 3 * i * 12 + 3 * j, 12);
      }
    });
  }

 private:
  // fn(vertex, offset of its 3 gradient entries) for every vertex of every element.
  template <typename Fn>
  void ForEachElementVertex(const Fn& fn) const {
    for (std::size_t e = 0; e < triangles_.size(); ++e)
      for (int i = 0; i < 3; ++i) fn(triangles_[e][i], kTriangleF * e + 3 * i);
    for (std::size_t e = 0; e < hinges_.size(); ++e)
      for (int i = 0; i < 4; ++i) fn(hinges_[e][i], hinge_f_base_ + kHingeF * e + 3 * i);
  }
  int num_vertices_;
  std::vector<std::array<int, 3>> triangles_;
  std::vector<std::array<int, 4>> hinges_;
  std::size_t hinge_f_base_ = 0, hinge_m_base_ = 0;
  std::vector<int> row_start_, block_col_;
  std::vector<int> pair_block_;  // per element vertex pair (i, j): triangles, then hinges
  std::vector<int> f_start_;
  std::vector<std::size_t> f_source_;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_MODEL_SYSTEM_STRUCTURE_H_
