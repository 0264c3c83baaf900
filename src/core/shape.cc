// shellspace/shape.cc
#include "shellspace/shape.h"

#include <string>

#include "shellspace/mesh_io.h"
#include "io/file_io.h"

namespace shellspace {
namespace {

std::string FaceName(const Faces& faces, Eigen::Index f) {
  return "(" + std::to_string(faces(f, 0)) + ", " + std::to_string(faces(f, 1)) + ", " +
         std::to_string(faces(f, 2)) + ")";
}

// The first difference between a file's faces and the reference topology's, or "".
std::string FaceDifference(const Faces& faces, const Topology& topology) {
  if (faces.rows() != topology.faces.rows()) {
    return "has " + std::to_string(faces.rows()) + " faces but the reference mesh has " +
           std::to_string(topology.faces.rows());
  }
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    if (faces.row(f) != topology.faces.row(f)) {
      return "face " + std::to_string(f) + " is " + FaceName(faces, f) + " but in the reference mesh it is " +
             FaceName(topology.faces, f);
    }
  }
  return "";
}

}  // namespace

Shape LoadShape(const std::string& path) {
  ReadMeshOptions options;
  options.require_all_vertices_used = true;  // found while reading, before the mesh is stored
  MeshData mesh = ReadMesh(path, options);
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
