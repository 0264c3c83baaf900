// multires/level_restriction.h
//
// A coarse level from its surviving fine vertices and its faces: the one place where
// both kinds of coarsening (subdivision_levels.h, simultaneous_decimation.h) build the
// topology and restrict the shapes and the fixed mask.
#ifndef SHELLSPACE_MULTIRES_LEVEL_RESTRICTION_H_
#define SHELLSPACE_MULTIRES_LEVEL_RESTRICTION_H_

#include <vector>

#include "shellspace/mesh_hierarchy.h"

namespace shellspace {

// The level with vertices fine_vertex (strictly increasing fine indices) and `faces`
// (indices into fine_vertex), shapes the fine rows, fixed mask the fine entries
// (empty stays empty, motion kept). Throws shellspace::Error where Topology::FromFaces
// rejects the faces.
MeshLevel RestrictLevel(const MeshLevel& fine, std::vector<int> fine_vertex, const Faces& faces);

}  // namespace shellspace

#endif  // SHELLSPACE_MULTIRES_LEVEL_RESTRICTION_H_
