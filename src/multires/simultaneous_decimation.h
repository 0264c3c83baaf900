// multires/simultaneous_decimation.h
//
// One coarser level of a set of shapes in correspondence by half-edge collapses that
// CGAL's edge_collapse (Surface_mesh_simplification) drives on one Surface_mesh of the
// common connectivity. The policies decide for all shapes together:
//  - cost: the sum over the shapes of the Garland-Heckbert quadric error of moving the
//    removed vertex onto the kept one (each shape has its own per-vertex quadrics: the
//    area-weighted planes of the incident faces, plus planes through each boundary edge
//    perpendicular to its face; the removed vertex's quadrics are added to the kept
//    one's), both directions tried and the cheaper one taken (ties: the higher index
//    is removed), plus per shape 1e-6 times the squared edge length times the shape's
//    mean squared edge length (a tie-breaker of the quadrics' units), so that flat
//    regions, where the quadrics vanish, decimate short edges first and evenly;
//  - placement: the kept vertex stays where it is in every shape (nested levels);
//  - rules: a boundary vertex is removed only into a boundary neighbour along a
//    boundary edge (so the boundary loops keep their number; CGAL's link condition
//    keeps the Euler characteristic and refuses to close a loop); a vertex only into
//    a neighbour of its own kind, fixed into fixed and free into free (so the fixed and
//    the free regions keep their extent and the interface between them its place, a
//    lone fixed or free vertex survives, every free region keeps a vertex; the coarse
//    mask is the surviving fixed vertices);
//  - filter: a collapse is refused if in any shape a triangle it creates has quality
//    4 sqrt(3) area / (sum of squared edges) below min_triangle_quality (1 for an
//    equilateral triangle), or a unit normal n with n . N_v < cos(max_normal_deviation)
//    at one of its corners v, N_v the unit area-weighted normal of the input level's
//    triangles around v in that shape (so no triangle flips against the input surface);
//    CGAL's own geometric test (no fold between adjacent new triangles) applies to the
//    first shape. Triangles no collapse touches stay as they are, so an input triangle
//    worse than the thresholds can survive.
// Boundary and interior vertices keep their kind through every collapse.
// It stops at target_vertices or when no collapse is allowed. Survivors are numbered
// in increasing input index. Deterministic: the same input gives the same level bit for
// bit. Cost about O(n log n * S) for n vertices and S shapes.
#ifndef SHELLSPACE_MULTIRES_SIMULTANEOUS_DECIMATION_H_
#define SHELLSPACE_MULTIRES_SIMULTANEOUS_DECIMATION_H_

#include "shellspace/mesh_hierarchy.h"

namespace shellspace {

struct DecimationOptions {
  int target_vertices = 0;
  double min_triangle_quality = 0.3;
  double max_normal_deviation_degrees = 60.0;
};

// The decimated level of `fine` (from_subdivision false). Throws shellspace::Error
// for a level without shapes.
MeshLevel DecimateLevel(const MeshLevel& fine, const DecimationOptions& options);

}  // namespace shellspace

#endif  // SHELLSPACE_MULTIRES_SIMULTANEOUS_DECIMATION_H_
