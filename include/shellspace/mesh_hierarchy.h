// shellspace/mesh_hierarchy.h
//
// A hierarchy of coarser meshes for a set of shapes in correspondence (one topology),
// for multiresolution solves: solve on a coarse level, prolong, finish on the fine one.
//
// Every coarse level is nested in the level above it: its vertices are a subset of the
// finer level's vertices (coarse vertex i is fine vertex fine_vertex[i]) at the same
// positions in every shape, and its triangles are those of the finer surface after
// the removed vertices are collapsed away. Two ways to get the levels:
//  - decimation: half-edge collapses of all shapes together, each collapse chosen by
//    the sum over the shapes of its quadric errors (so that no shape loses its
//    features), never one that flips or degenerates a triangle in any shape or breaks
//    manifoldness (CGAL's surface mesh simplification drives the collapses);
//  - subdivision: where the mesh is a 1-to-4 midpoint subdivision (subdivision.h) of a
//    coarser mesh in every shape (new vertices at their edge's midpoints), the exact
//    coarse mesh it was made from.
// A fixed vertex (fixed_vertices.h) of the fine level stays fixed where it survives.
// The details (criteria, tolerances) are in src/multires/simultaneous_decimation.h and
// src/multires/subdivision_levels.h.
#ifndef SHELLSPACE_MESH_HIERARCHY_H_
#define SHELLSPACE_MESH_HIERARCHY_H_

#include <vector>

#include "shellspace/fixed_vertices.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// One level of a hierarchy. For levels[0] (the input) fine_vertex is the identity.
struct MeshLevel {
  Topology topology;
  // Coarse vertex i is vertex fine_vertex[i] of the next finer level.
  std::vector<int> fine_vertex;
  // The problem's shapes on this level's vertices, in the order given.
  std::vector<Positions> shapes;
  FixedVertices fixed;
  // True where this level is the exact coarse mesh of a midpoint subdivision.
  bool from_subdivision = false;
};

struct MeshHierarchy {
  // levels[0] is the finest (the input), levels.back() the coarsest.
  std::vector<MeshLevel> levels;
};

struct HierarchyOptions {
  // Levels in all, the input included (1: the input alone).
  int num_levels = 2;
  // Each decimated level keeps about this fraction of the finer level's vertices
  // (ceil(vertex_ratio n) is its target), in (0, 1).
  double vertex_ratio = 0.25;
  // No level has fewer than this many vertices (fewer levels are built instead), >= 3.
  int min_vertices = 100;
  // Look for exact subdivision levels first (false: decimate every level).
  bool detect_subdivision = true;
  // A decimation never creates a triangle of quality 4 sqrt(3) area / (sum of its
  // squared edges) below this in any shape (1: equilateral), in [0, 1).
  double min_triangle_quality = 0.3;
  // Nor one whose normal in a shape turns more than this from the area-weighted vertex
  // normal of the finer level at any of its corners, in (0, 180].
  double max_normal_deviation_degrees = 60.0;
};

// The hierarchy of `shapes` (each topology.num_vertices x 3, at least one) with
// `fixed` on the input level. Order: while the current coarsest level is an exact
// midpoint subdivision (and detect_subdivision), its coarse mesh is the next level;
// below the first level that is not, each level is decimated from the one above to
// about vertex_ratio of its vertices. The hierarchy ends early where a level would
// fall below min_vertices or a decimation gets less than halfway to its target (no
// collapse left that the rules allow) or would have every vertex fixed where the one
// above has free ones. Fixed vertices: the coarse mask is the fine mask on the
// surviving vertices; decimation removes a fixed vertex only into a fixed neighbour
// and a free one only into a free neighbour, so both regions keep their extent.
// Decimation costs about O(n log n) per level and shape, subdivision
// detection O(n). Deterministic. Throws shellspace::Error for no shapes, a shape or
// mask of the wrong size, or an option outside its range.
MeshHierarchy BuildMeshHierarchy(const Topology& topology, const std::vector<Positions>& shapes,
                                 const FixedVertices& fixed, const HierarchyOptions& options = HierarchyOptions());

}  // namespace shellspace

#endif  // SHELLSPACE_MESH_HIERARCHY_H_
