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

// Reads a mesh that must share `topology` (same vertex count and face list); throws
// shellspace::Error naming the file and the difference otherwise.
Positions LoadCompatiblePositions(const std::string& path, const Topology& topology);

}  // namespace shellspace

#endif  // SHELLSPACE_SHAPE_H_
