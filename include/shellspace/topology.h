// shellspace/topology.h
//
// Connectivity of a triangle mesh, derived from its faces: unique edges, interior
// edges as hinges with their two opposite vertices, boundary edges and loops, and
// connected components. All shapes of one computation share one Topology.
//
// Hinge convention: interior edge (i, j) with face0 = (i, j, k) in that cyclic order
// and face1 = (j, i, l) in that cyclic order (faces are consistently oriented, so the
// shared edge runs i -> j in face0 and j -> i in face1). k and l are the vertices
// opposite the edge in face0 and face1.
#ifndef SHELLSPACE_TOPOLOGY_H_
#define SHELLSPACE_TOPOLOGY_H_

#include <array>
#include <vector>

#include "shellspace/types.h"

namespace shellspace {

struct Hinge {
  int i, j;          // the edge, oriented as in face0
  int k, l;          // opposite vertices in face0 and face1
  int face0, face1;  // face indices
};

struct Topology {
  int num_vertices = 0;
  Faces faces;
  // Unique undirected edges, (v0, v1) with v0 < v1, sorted lexicographically.
  std::vector<std::array<int, 2>> edges;
  // Interior edges (exactly two incident faces), in the order of `edges`; i < j,
  // i.e. face0 is the face that traverses the edge from its smaller vertex.
  std::vector<Hinge> hinges;
  // Boundary edges (one incident face), oriented as in their face.
  std::vector<std::array<int, 2>> boundary_edges;
  // Boundary loops, each a closed cycle of vertex indices in face orientation order
  // (consecutive entries, and last to first, are boundary edges), first vertex not
  // repeated at the end.
  std::vector<std::vector<int>> boundary_loops;
  // Connected component (through faces) of each vertex, 0 .. num_components - 1.
  std::vector<int> vertex_component;
  int num_components = 0;

  int num_faces() const { return static_cast<int>(faces.rows()); }

  // Builds and validates the topology of a triangle mesh with `num_vertices`
  // vertices. Throws shellspace::Error (message without a file name; callers that
  // know the file prefix it) on: no faces, indices out of range, a face with a
  // repeated vertex, an edge with more than two faces (non-manifold), two faces that
  // traverse a shared edge in the same direction (inconsistent orientation), a
  // non-manifold vertex (faces around it not one fan), and vertices that no face
  // uses (they would carry no energy).
  static Topology FromFaces(const Faces& faces, int num_vertices);

  // True if `faces` is exactly this topology's face list (same order, same indices).
  bool SameConnectivity(const Faces& other_faces, int other_num_vertices) const;
};

}  // namespace shellspace

#endif  // SHELLSPACE_TOPOLOGY_H_
