// shellspace/shape.cc
#include "shellspace/shape.h"

#include <algorithm>
#include <array>
#include <string>
#include <vector>

#include "shellspace/mesh_io.h"
#include "io/file_io.h"

namespace shellspace {
namespace {

std::string FaceName(const Faces& faces, Eigen::Index f) {
  return "(" + std::to_string(faces(f, 0)) + ", " + std::to_string(faces(f, 1)) + ", " +
         std::to_string(faces(f, 2)) + ")";
}

// An oriented triangle as one key: its vertices rotated cyclically (orientation kept)
// so that the smallest comes first.
using TriangleKey = std::array<int, 3>;
TriangleKey KeyOf(int a, int b, int c) {
  if (a <= b && a <= c) return {a, b, c};
  if (b <= a && b <= c) return {b, c, a};
  return {c, a, b};
}
TriangleKey KeyOf(const Faces& faces, Eigen::Index f) { return KeyOf(faces(f, 0), faces(f, 1), faces(f, 2)); }

std::vector<TriangleKey> SortedKeys(const Faces& faces) {
  std::vector<TriangleKey> keys(faces.rows());
  for (Eigen::Index f = 0; f < faces.rows(); ++f) keys[f] = KeyOf(faces, f);
  std::sort(keys.begin(), keys.end());
  return keys;
}

// The first difference between a file's faces and the reference topology's, or "".
// The same oriented triangles in another order, or with their vertices rotated, are the
// same surface (the positions index the same vertices): no difference.
std::string FaceDifference(const Faces& faces, const Topology& topology) {
  if (faces.rows() != topology.faces.rows()) {
    return "has " + std::to_string(faces.rows()) + " faces but the reference mesh has " +
           std::to_string(topology.faces.rows());
  }
  if (faces == topology.faces) return "";
  const std::vector<TriangleKey> reference = SortedKeys(topology.faces);
  std::vector<TriangleKey> seen;  // the file's triangles matched so far (duplicates count)
  std::vector<int> used(reference.size(), 0);
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const TriangleKey key = KeyOf(faces, f);
    auto range = std::equal_range(reference.begin(), reference.end(), key);
    const auto free = std::find_if(range.first, range.second,
                                   [&](const TriangleKey& k) { return used[&k - reference.data()] == 0; });
    if (free != range.second) {
      used[free - reference.begin()] = 1;
      continue;
    }
    if (range.first != range.second)
      return "face " + std::to_string(f) + " " + FaceName(faces, f) + " appears twice";
    const TriangleKey reversed = KeyOf(faces(f, 2), faces(f, 1), faces(f, 0));
    if (std::binary_search(reference.begin(), reference.end(), reversed))
      return "face " + std::to_string(f) + " " + FaceName(faces, f) +
             " has the opposite orientation of the reference mesh's triangle";
    return "face " + std::to_string(f) + " " + FaceName(faces, f) + " is not a triangle of the reference mesh";
  }
  return "";
}

}  // namespace

Shape LoadShape(const std::string& path) {
  MeshData mesh = ReadMesh(path);
  Shape shape;
  try {
    shape.topology = Topology::FromFaces(mesh.faces, static_cast<int>(mesh.vertices.rows()));
  } catch (const Error& e) {
    throw internal::FileError(path, e.what());
  }
  shape.positions = std::move(mesh.vertices);
  shape.notes = std::move(mesh.notes);
  return shape;
}

Positions LoadCompatiblePositions(const std::string& path, const Topology& topology) {
  MeshData mesh = ReadMesh(path);
  if (mesh.vertices.rows() != topology.num_vertices) {
    throw internal::FileError(path, "has " + std::to_string(mesh.vertices.rows()) +
                              " vertices but the reference mesh has " +
                              std::to_string(topology.num_vertices));
  }
  const std::string difference = FaceDifference(mesh.faces, topology);
  if (!difference.empty()) throw internal::FileError(path, difference);
  return std::move(mesh.vertices);
}

}  // namespace shellspace
