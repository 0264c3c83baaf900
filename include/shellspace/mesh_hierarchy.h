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
  // Each decimated level keeps about this fraction of the finer level's vertices.
  double vertex_ratio = 0.25;
  // No level is decimated below this many vertices (fewer levels are built instead).
  int min_vertices = 100;
};

// The hierarchy of `shapes` (each topology.num_vertices x 3, at least one) with
// `fixed` on the input level. Exact subdivision levels are used where they exist,
// decimation otherwise. Throws shellspace::Error for bad input.
MeshHierarchy BuildMeshHierarchy(const Topology& topology, const std::vector<Positions>& shapes,
                                 const FixedVertices& fixed, const HierarchyOptions& options = HierarchyOptions());

}  // namespace shellspace

#endif  // SHELLSPACE_MESH_HIERARCHY_H_
