#include "shellspace/subdivision.h"

#include <algorithm>
#include <map>
#include <string>
#include <utility>

namespace shellspace {
namespace {

SubdividedShapes SubdivideOnce(const Topology& topology, const std::vector<Positions>& shapes) {
  const int n = topology.num_vertices;
  std::map<std::pair<int, int>, int> edge_vertex;
  for (size_t e = 0; e < topology.edges.size(); ++e)
    edge_vertex[{topology.edges[e][0], topology.edges[e][1]}] = n + static_cast<int>(e);
  auto mid = [&edge_vertex](int u, int v) { return edge_vertex.at({std::min(u, v), std::max(u, v)}); };
  const int num_faces = topology.num_faces();
  Faces faces(4 * num_faces, 3);
  for (int f = 0; f < num_faces; ++f) {
    const int a = topology.faces(f, 0), b = topology.faces(f, 1), c = topology.faces(f, 2);
    const int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
    faces.row(4 * f) << a, ab, ca;
    faces.row(4 * f + 1) << ab, b, bc;
    faces.row(4 * f + 2) << ca, bc, c;
    faces.row(4 * f + 3) << ab, bc, ca;
  }
  const int fine_vertices = n + static_cast<int>(topology.edges.size());
  SubdividedShapes out;
  out.topology = Topology::FromFaces(faces, fine_vertices);
  for (const Positions& shape : shapes) {
    Positions fine(fine_vertices, 3);
    fine.topRows(n) = shape;
    for (size_t e = 0; e < topology.edges.size(); ++e)
      fine.row(n + e) = 0.5 * (shape.row(topology.edges[e][0]) + shape.row(topology.edges[e][1]));
    out.shapes.push_back(std::move(fine));
  }
  return out;
}

}  // namespace

SubdividedShapes SubdivideMidpoint(const Topology& topology, const std::vector<Positions>& shapes, int levels) {
  if (levels < 0) throw Error("subdivision: the number of levels must be >= 0, got " + std::to_string(levels));
  for (const Positions& shape : shapes)
    if (shape.rows() != topology.num_vertices || shape.cols() != 3)
      throw Error("subdivision: a shape has " + std::to_string(shape.rows()) + " vertices, the topology " +
                  std::to_string(topology.num_vertices));
  SubdividedShapes out{topology, shapes};
  for (int level = 0; level < levels; ++level) out = SubdivideOnce(out.topology, out.shapes);
  return out;
}

}  // namespace shellspace
