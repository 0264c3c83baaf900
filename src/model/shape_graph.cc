#include "model/shape_graph.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "shellspace/types.h"

namespace shellspace {
namespace internal {

ShapeGraph::ShapeGraph(int num_shapes, std::vector<int> free_shapes, std::vector<ShapeSegment> segments)
    : num_shapes_(num_shapes), free_shapes_(std::move(free_shapes)), segments_(std::move(segments)) {
  if (num_shapes_ < 1) throw Error("shape graph: no shapes");
  block_.assign(num_shapes_, -1);
  for (int b = 0; b < num_blocks(); ++b) {
    const int s = free_shapes_[b];
    if (s < 0 || s >= num_shapes_ || block_[s] >= 0)
      throw Error("shape graph: free shape " + std::to_string(s) + " is out of range or listed twice");
    block_[s] = b;
  }
  lower_.assign(num_blocks(), {});
  std::vector<bool> used(num_blocks(), false);
  for (const ShapeSegment& e : segments_) {
    if (e.undeformed < 0 || e.undeformed >= num_shapes_ || e.deformed < 0 || e.deformed >= num_shapes_ ||
        e.undeformed == e.deformed)
      throw Error("shape graph: a segment must join two distinct shapes in range");
    if (!(e.weight > 0.0) || !std::isfinite(e.weight)) throw Error("shape graph: segment weights must be finite and > 0");
    const int bu = block_[e.undeformed], bd = block_[e.deformed];
    if (bu < 0 && bd < 0) throw Error("shape graph: a segment joins two constant shapes");
    if (bu >= 0) used[bu] = true;
    if (bd >= 0) used[bd] = true;
    if (bu >= 0 && bd >= 0) lower_[std::max(bu, bd)].push_back(std::min(bu, bd));
  }
  for (int b = 0; b < num_blocks(); ++b) {
    if (!used[b]) throw Error("shape graph: free shape " + std::to_string(free_shapes_[b]) + " is in no segment");
    std::vector<int>& lower = lower_[b];
    std::sort(lower.begin(), lower.end());
    lower.erase(std::unique(lower.begin(), lower.end()), lower.end());
  }
}

ShapeGraph ShapeGraph::Chain(int num_steps) {
  if (num_steps < 2) throw Error("shape graph: a chain needs K >= 2 steps");
  std::vector<int> free_shapes;
  for (int k = 1; k < num_steps; ++k) free_shapes.push_back(k);
  std::vector<ShapeSegment> segments;
  for (int k = 1; k <= num_steps; ++k) segments.push_back({k - 1, k, static_cast<double>(num_steps)});
  return ShapeGraph(num_steps + 1, std::move(free_shapes), std::move(segments));
}

}  // namespace internal
}  // namespace shellspace
