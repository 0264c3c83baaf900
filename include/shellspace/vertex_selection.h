// shellspace/vertex_selection.h
//
// Sets of vertices (fixed vertices of a solve): reading index files and selecting
// vertices from the topology or the positions. Selections are sorted vertex indices;
// masks are std::vector<bool> with one entry per vertex.
#ifndef SHELLSPACE_VERTEX_SELECTION_H_
#define SHELLSPACE_VERTEX_SELECTION_H_

#include <string>
#include <vector>

#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// Reads zero-based vertex indices separated by white space; text from '#' to the end
// of a line is a comment. Throws shellspace::Error naming the file and line for a
// missing file, a token that is not a non-negative integer, or an index >= num_vertices.
// Duplicates are allowed (and ignored by VertexMask).
std::vector<int> ReadVertexIndexFile(const std::string& path, int num_vertices);

// Writes indices one per line with a comment header; atomically (temp + rename).
void WriteVertexIndexFile(const std::string& path, const std::vector<int>& indices, const std::string& comment);

// The mask of `indices` over num_vertices vertices.
std::vector<bool> VertexMask(const std::vector<int>& indices, int num_vertices);

// All vertices on boundary loops, or only the loop through `on_loop_with` if >= 0
// (throws if that vertex is on no boundary loop). Sorted ascending.
std::vector<int> BoundaryVertices(const Topology& topology, int on_loop_with = -1);

// The n-ring of `vertex`: every vertex joined to it by a path of at most n edges
// (n <= 0: the vertex alone). Sorted ascending. Breadth-first search over
// topology.edges, O(V + E) whatever n (the adjacency is built each call). Throws
// shellspace::Error ("ring: vertex ... out of range") for a vertex not in [0, V).
std::vector<int> VertexRing(const Topology& topology, int vertex, int n);

// The vertices whose position lies in the closed axis-aligned box [min, max]: min(c)
// <= positions(v, c) <= max(c) for each coordinate c, bounds included (a box with
// min(c) > max(c) selects nothing). Sorted ascending, O(V).
std::vector<int> VerticesInBox(const Positions& positions, const Eigen::Vector3d& min, const Eigen::Vector3d& max);

}  // namespace shellspace

#endif  // SHELLSPACE_VERTEX_SELECTION_H_
