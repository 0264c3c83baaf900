#include "shellspace/mesh_hierarchy.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <optional>
#include <string>
#include <utility>

#include "multires/simultaneous_decimation.h"
#include "multires/subdivision_levels.h"

namespace shellspace {
namespace {

void Validate(const Topology& topology, const std::vector<Positions>& shapes, const FixedVertices& fixed,
              const HierarchyOptions& options) {
  const std::string where = "mesh hierarchy: ";
  if (shapes.empty()) throw Error(where + "no shapes given");
  for (size_t s = 0; s < shapes.size(); ++s)
    if (shapes[s].rows() != topology.num_vertices)
      throw Error(where + "shape " + std::to_string(s) + " has " + std::to_string(shapes[s].rows()) +
                  " vertices, the topology " + std::to_string(topology.num_vertices));
  fixed.Validate(topology.num_vertices, "mesh hierarchy");
  if (options.num_levels < 1) throw Error(where + "num_levels must be >= 1, got " + std::to_string(options.num_levels));
  if (!(options.vertex_ratio > 0 && options.vertex_ratio < 1))
    throw Error(where + "vertex_ratio must be in (0, 1), got " + std::to_string(options.vertex_ratio));
  if (options.min_vertices < 3)
    throw Error(where + "min_vertices must be >= 3, got " + std::to_string(options.min_vertices));
  if (!(options.min_triangle_quality >= 0 && options.min_triangle_quality < 1))
    throw Error(where + "min_triangle_quality must be in [0, 1), got " + std::to_string(options.min_triangle_quality));
  if (!(options.max_normal_deviation_degrees > 0 && options.max_normal_deviation_degrees <= 180))
    throw Error(where + "max_normal_deviation_degrees must be in (0, 180], got " +
                std::to_string(options.max_normal_deviation_degrees));
}

bool AnyFree(const FixedVertices& fixed) {
  return fixed.mask.empty() || std::find(fixed.mask.begin(), fixed.mask.end(), false) != fixed.mask.end();
}

// The next coarser level below `fine`, or nullopt where the hierarchy ends.
std::optional<MeshLevel> CoarsenOnce(const MeshLevel& fine, bool try_subdivision, const HierarchyOptions& options) {
  const int n = fine.topology.num_vertices;
  if (try_subdivision) {
    std::optional<MeshLevel> exact = CoarsenSubdivision(fine);
    if (exact) {
      if (exact->topology.num_vertices < options.min_vertices) return std::nullopt;
      return exact;
    }
  }
  DecimationOptions decimation;
  decimation.target_vertices = static_cast<int>(std::ceil(options.vertex_ratio * n));
  decimation.min_triangle_quality = options.min_triangle_quality;
  decimation.max_normal_deviation_degrees = options.max_normal_deviation_degrees;
  if (decimation.target_vertices < options.min_vertices || decimation.target_vertices >= n) return std::nullopt;
  MeshLevel coarse = DecimateLevel(fine, decimation);
  // A level that got less than halfway to its target saves too little to be worth a solve.
  if (n - coarse.topology.num_vertices < (n - decimation.target_vertices) / 2) return std::nullopt;
  return coarse;
}

// CoarsenOnce, except that a level with nothing left to solve for (every vertex fixed
// where the finer level had free ones) ends the hierarchy too.
std::optional<MeshLevel> Coarsen(const MeshLevel& fine, bool try_subdivision, const HierarchyOptions& options) {
  std::optional<MeshLevel> coarse = CoarsenOnce(fine, try_subdivision, options);
  if (coarse && AnyFree(fine.fixed) && !AnyFree(coarse->fixed)) return std::nullopt;
  return coarse;
}

}  // namespace

MeshHierarchy BuildMeshHierarchy(const Topology& topology, const std::vector<Positions>& shapes,
                                 const FixedVertices& fixed, const HierarchyOptions& options) {
  Validate(topology, shapes, fixed, options);
  MeshHierarchy hierarchy;
  MeshLevel input;
  input.topology = topology;
  input.fine_vertex.resize(topology.num_vertices);
  std::iota(input.fine_vertex.begin(), input.fine_vertex.end(), 0);
  input.shapes = shapes;
  input.fixed = fixed;
  hierarchy.levels.push_back(std::move(input));
  bool try_subdivision = options.detect_subdivision;
  while (static_cast<int>(hierarchy.levels.size()) < options.num_levels) {
    std::optional<MeshLevel> coarse = Coarsen(hierarchy.levels.back(), try_subdivision, options);
    if (!coarse) break;
    // A decimated mesh is no midpoint subdivision: the levels below it are decimated too.
    try_subdivision = try_subdivision && coarse->from_subdivision;
    hierarchy.levels.push_back(std::move(*coarse));
  }
  return hierarchy;
}

}  // namespace shellspace
