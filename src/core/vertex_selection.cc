#include "shellspace/vertex_selection.h"

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <utility>

#include "shellspace/mesh_io.h"
#include "io/file_io.h"
#include "shellspace/path_io.h"

namespace shellspace {

std::vector<int> ReadVertexIndexFile(const std::string& path, int num_vertices) {
  std::string text;
  try {
    text = internal::ReadInputFile(path);
  } catch (const Error& e) {
    throw internal::FileError(path, "cannot open vertex index file (" + internal::ReasonOf(e, path) + ")");
  }
  std::vector<int> indices;
  int line_number = 1;
  std::size_t pos = 0;
  const auto is_space = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f'; };
  while (pos < text.size()) {
    const char c = text[pos];
    if (c == '\n') {
      ++line_number, ++pos;
    } else if (c == '#') {
      pos = std::min(text.find('\n', pos), text.size());
    } else if (is_space(c)) {
      ++pos;
    } else {
      std::size_t end = pos;
      while (end < text.size() && text[end] != '\n' && text[end] != '#' && !is_space(text[end])) ++end;
      const std::string token = text.substr(pos, end - pos);
      pos = end;
      long long value = -1;
      const auto [stop, error] = std::from_chars(token.data(), token.data() + token.size(), value);
      if (error != std::errc() || stop != token.data() + token.size() || value < 0) {
        throw internal::FileError(path, "line " + std::to_string(line_number) + ": '" + token +
                                  "' is not a non-negative vertex index");
      }
      if (value >= num_vertices) {
        throw internal::FileError(path, "line " + std::to_string(line_number) + ": vertex index " + token +
                                  " out of range [0, " + std::to_string(num_vertices) + ")");
      }
      indices.push_back(static_cast<int>(value));
    }
  }
  return indices;
}

void WriteVertexIndexFile(const std::string& path, const std::vector<int>& indices, const std::string& comment) {
  std::ostringstream out;
  out << "# " << comment << "\n";
  for (int v : indices) out << v << "\n";
  internal::WriteTextFileAtomically(path, out.str());
}

std::vector<bool> VertexMask(const std::vector<int>& indices, int num_vertices) {
  std::vector<bool> mask(num_vertices, false);
  for (int v : indices) {
    if (v < 0 || v >= num_vertices) throw Error("vertex index " + std::to_string(v) + " out of range");
    mask[v] = true;
  }
  return mask;
}

std::vector<int> BoundaryVertices(const Topology& topology, int on_loop_with) {
  std::vector<int> vertices;
  bool found = on_loop_with < 0;
  for (const std::vector<int>& loop : topology.boundary_loops) {
    if (on_loop_with >= 0 && std::find(loop.begin(), loop.end(), on_loop_with) == loop.end()) continue;
    found = true;
    vertices.insert(vertices.end(), loop.begin(), loop.end());
  }
  if (!found) throw Error("vertex " + std::to_string(on_loop_with) + " is on no boundary loop");
  std::sort(vertices.begin(), vertices.end());
  return vertices;
}

std::vector<int> VertexRing(const Topology& topology, int vertex, int n) {
  const int m = topology.num_vertices;
  if (vertex < 0 || vertex >= m)
    throw Error("ring: vertex " + std::to_string(vertex) + " out of range [0, " + std::to_string(m) + ")");
  std::vector<std::vector<int>> adjacent(m);
  for (const auto& [u, v] : topology.edges) adjacent[u].push_back(v), adjacent[v].push_back(u);
  std::vector<int> distance(m, -1);
  std::vector<int> frontier = {vertex}, ring = {vertex};
  distance[vertex] = 0;
  for (int d = 1; d <= n && !frontier.empty(); ++d) {
    std::vector<int> next;
    for (int u : frontier)
      for (int w : adjacent[u])
        if (distance[w] < 0) distance[w] = d, next.push_back(w), ring.push_back(w);
    frontier = std::move(next);
  }
  std::sort(ring.begin(), ring.end());
  return ring;
}

std::vector<int> VerticesInBox(const Positions& positions, const Eigen::Vector3d& min, const Eigen::Vector3d& max) {
  std::vector<int> inside;
  for (Eigen::Index v = 0; v < positions.rows(); ++v) {
    bool in = true;
    for (int c = 0; c < 3; ++c) in = in && positions(v, c) >= min[c] && positions(v, c) <= max[c];
    if (in) inside.push_back(static_cast<int>(v));
  }
  return inside;
}

}  // namespace shellspace
