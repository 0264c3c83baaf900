// shellspace/vertex_selection.h
//
// Sets of vertices (fixed vertices of a solve): reading index files and selecting
// vertices from the topology. Masks are std::vector<bool> with one entry per vertex.
#ifndef SHELLSPACE_VERTEX_SELECTION_H_
#define SHELLSPACE_VERTEX_SELECTION_H_

#include <string>
#include <vector>

#include "shellspace/topology.h"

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

}  // namespace shellspace

#endif  // SHELLSPACE_VERTEX_SELECTION_H_
