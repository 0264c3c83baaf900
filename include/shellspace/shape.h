// shellspace/shape.h
//
// A mesh that is ready for shellspace: positions plus validated topology, loaded
// from a file with every problem reported against that file.
#ifndef SHELLSPACE_SHAPE_H_
#define SHELLSPACE_SHAPE_H_

#include <string>
#include <vector>

#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

struct Shape {
  Topology topology;
  Positions positions;
  std::vector<std::string> notes;  // from reading, see MeshData::notes
};

// Reads a mesh file and builds its topology. Errors name the file:
// "a.ply: edge (3, 7) has 3 faces (non-manifold)".
Shape LoadShape(const std::string& path);

// Reads a mesh that must share `topology`: the same vertex count and the same oriented
// triangles, in any order and with their vertices rotated cyclically ((8, 7, 5) is
// (5, 8, 7)); throws shellspace::Error naming the file and the first face that differs
// otherwise (not a triangle of the reference, reversed, or repeated). Cost: O(m log m)
// for m faces where the face lists are not identical.
Positions LoadCompatiblePositions(const std::string& path, const Topology& topology);

}  // namespace shellspace

#endif  // SHELLSPACE_SHAPE_H_
