// Internal: a weighted sum of elastic energies over a graph of shapes,
//     E = sum_e w_e W[s_{u_e}, s_{d_e}],
// the objective of every Newton solve over shapes. Its shapes are constant (given) or
// free (solved for); each segment e deforms shape u_e (undeformed) into d_e (deformed)
// with weight w_e > 0. A discrete path s_0 .. s_K is the chain of K segments of weight
// K with s_1 .. s_{K-1} free (path_energy.h); the elastic average of s_1 .. s_n has one
// free shape and the segments (s_i, mean) with weights a_i; the geodesic mean has n
// chains that end in one shared free shape (mean.h).
//
// The free shapes are numbered as blocks b = 0 .. num_blocks() - 1 in the order given:
// the order of the unknowns and of the Hessian's block rows and columns. Two blocks are
// adjacent where a segment joins them; lower_neighbours(b) lists the adjacent blocks
// before b, ascending: the off-diagonal blocks of b's column in the Hessian's upper
// triangle. Building costs O(shapes + segments).
#ifndef SHELLSPACE_SRC_MODEL_SHAPE_GRAPH_H_
#define SHELLSPACE_SRC_MODEL_SHAPE_GRAPH_H_

#include <vector>

namespace shellspace {
namespace internal {

struct ShapeSegment {
  int undeformed = 0;  // u: the first argument of W
  int deformed = 0;    // d: the second argument of W
  double weight = 1.0;
  bool operator==(const ShapeSegment& o) const {
    return undeformed == o.undeformed && deformed == o.deformed && weight == o.weight;
  }
};

class ShapeGraph {
 public:
  // `free_shapes`: the free shapes in block order (distinct, in [0, num_shapes)).
  // Every segment joins two distinct shapes, at least one of them free, with a finite
  // weight > 0, and every free shape is in a segment. Throws shellspace::Error otherwise.
  ShapeGraph(int num_shapes, std::vector<int> free_shapes, std::vector<ShapeSegment> segments);

  // The path s_0 .. s_K (K >= 2): segments (k - 1, k) of weight K, s_1 .. s_{K-1} free
  // in that order.
  static ShapeGraph Chain(int num_steps);

  int num_shapes() const { return num_shapes_; }
  int num_blocks() const { return static_cast<int>(free_shapes_.size()); }
  // The shape of block b, and the block of a shape (-1 for a constant one).
  int shape(int block) const { return free_shapes_[block]; }
  int block(int shape) const { return block_[shape]; }
  const std::vector<ShapeSegment>& segments() const { return segments_; }
  // The blocks before b that a segment joins to b, ascending.
  const std::vector<int>& lower_neighbours(int block) const { return lower_[block]; }

  bool operator==(const ShapeGraph& o) const {
    return num_shapes_ == o.num_shapes_ && free_shapes_ == o.free_shapes_ && segments_ == o.segments_;
  }
  bool operator!=(const ShapeGraph& o) const { return !(*this == o); }

 private:
  int num_shapes_;
  std::vector<int> free_shapes_;
  std::vector<ShapeSegment> segments_;
  std::vector<int> block_;
  std::vector<std::vector<int>> lower_;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_MODEL_SHAPE_GRAPH_H_
