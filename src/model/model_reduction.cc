#include "model/model_reduction.h"

#include <string>

#include "shellspace/reference.h"

namespace shellspace {
namespace internal {

ActiveModel FindActiveModel(const Topology& topology, const std::vector<bool>& fixed, bool membrane, bool bending,
                            bool reduce) {
  const int m = topology.num_vertices;
  if (!fixed.empty() && static_cast<int>(fixed.size()) != m)
    throw Error("model: the fixed-vertex mask has " + std::to_string(fixed.size()) + " entries for " +
                std::to_string(m) + " vertices");
  auto is_free = [&](int v) { return fixed.empty() || !fixed[v]; };
  ActiveModel model;
  model.referenced.assign(m, false);
  for (int v = 0; v < m; ++v) model.num_free_vertices += is_free(v);
  auto keep = [&](std::initializer_list<int> vertices) {
    if (!reduce) return true;
    for (int v : vertices)
      if (is_free(v)) return true;
    return false;
  };
  auto reference = [&](std::initializer_list<int> vertices) {
    for (int v : vertices) model.referenced[v] = true;
  };
  if (membrane) {
    for (int f = 0; f < topology.num_faces(); ++f) {
      const int a = topology.faces(f, 0), b = topology.faces(f, 1), c = topology.faces(f, 2);
      if (keep({a, b, c})) {
        model.faces.push_back(f);
        reference({a, b, c});
      } else {
        model.dropped_faces.push_back(f);
      }
    }
  }
  if (bending) {
    for (int e = 0; e < static_cast<int>(topology.hinges.size()); ++e) {
      const Hinge& h = topology.hinges[e];
      if (keep({h.i, h.j, h.k, h.l})) {
        model.hinges.push_back(e);
        reference({h.i, h.j, h.k, h.l});
      } else {
        model.dropped_hinges.push_back(e);
      }
    }
  }
  for (int v = 0; v < m; ++v) model.num_referenced_vertices += model.referenced[v];
  return model;
}

ModelSize GraphModelSize(const ActiveModel& model, int num_segments, const std::vector<VertexDofs>& dofs) {
  ModelSize size;
  for (const VertexDofs& d : dofs) size.variables += d.num_dofs;
  size.vertices = static_cast<long long>(model.num_referenced_vertices) * static_cast<long long>(dofs.size());
  size.membrane_blocks = static_cast<long long>(model.faces.size()) * num_segments;
  size.bending_blocks = static_cast<long long>(model.hinges.size()) * num_segments;
  return size;
}

ModelSize FullGraphModelSize(const Topology& topology, int num_free_shapes, int num_segments, bool membrane,
                             bool bending) {
  ModelSize size;
  size.vertices = static_cast<long long>(topology.num_vertices) * num_free_shapes;
  size.variables = 3 * size.vertices;
  size.membrane_blocks = membrane ? static_cast<long long>(topology.num_faces()) * num_segments : 0;
  size.bending_blocks = bending ? static_cast<long long>(topology.hinges.size()) * num_segments : 0;
  return size;
}

ModelSize PathModelSize(const ActiveModel& model, int num_steps, const std::vector<VertexDofs>& dofs) {
  return num_steps < 2 ? ModelSize() : GraphModelSize(model, num_steps, dofs);
}

ModelSize FullPathModelSize(const Topology& topology, int num_steps, bool membrane, bool bending) {
  return num_steps < 2 ? ModelSize() : FullGraphModelSize(topology, num_steps - 1, num_steps, membrane, bending);
}

namespace {

Eigen::Vector3d Row(const Positions& s, int v) { return s.row(v).transpose(); }

}  // namespace

double DroppedEnergy(const Topology& topology, const Path& shapes, const ShapeGraph& graph, const Material& material,
                     const ActiveModel& model) {
  // Factored by the first weight, so that a path's equal weights K multiply its sum once.
  const std::vector<ShapeSegment>& segments = graph.segments();
  if (segments.empty()) return 0.0;
  const double unit = segments.front().weight;
  double energy = 0.0;
  for (const ShapeSegment& segment : segments) {
    const Positions& x = shapes[segment.undeformed];
    const Positions& y = shapes[segment.deformed];
    const double r = segment.weight / unit;
    for (int f : model.dropped_faces) {
      const Eigen::Vector3d xs[3] = {Row(x, topology.faces(f, 0)), Row(x, topology.faces(f, 1)), Row(x, topology.faces(f, 2))};
      const Eigen::Vector3d ys[3] = {Row(y, topology.faces(f, 0)), Row(y, topology.faces(f, 1)), Row(y, topology.faces(f, 2))};
      energy +=
          r * reference::MembraneTriangle(xs, ys, material.mu, material.lambda, reference::ElementOrder::kValue).energy;
    }
    for (int e : model.dropped_hinges) {
      const Hinge& h = topology.hinges[e];
      const Eigen::Vector3d xs[4] = {Row(x, h.i), Row(x, h.j), Row(x, h.k), Row(x, h.l)};
      const Eigen::Vector3d ys[4] = {Row(y, h.i), Row(y, h.j), Row(y, h.k), Row(y, h.l)};
      energy += r * (material.bending_weight * reference::HingeBending(xs, ys, reference::ElementOrder::kValue).energy);
    }
  }
  return unit * energy;
}

void AddElementGradients(const Topology& topology, const Positions& x, const Positions& y, const Material& material,
                         const std::vector<int>& faces, const std::vector<int>& hinges, Eigen::VectorXd* grad_x,
                         Eigen::VectorXd* grad_y) {
  for (int f : faces) {
    const int v[3] = {topology.faces(f, 0), topology.faces(f, 1), topology.faces(f, 2)};
    const Eigen::Vector3d xs[3] = {Row(x, v[0]), Row(x, v[1]), Row(x, v[2])};
    const Eigen::Vector3d ys[3] = {Row(y, v[0]), Row(y, v[1]), Row(y, v[2])};
    const reference::MembraneElement e =
        reference::MembraneTriangle(xs, ys, material.mu, material.lambda, reference::ElementOrder::kGradient);
    for (int a = 0; a < 3; ++a) {
      grad_x->segment<3>(3 * v[a]) += e.gradient.segment<3>(3 * a);
      grad_y->segment<3>(3 * v[a]) += e.gradient.segment<3>(9 + 3 * a);
    }
  }
  for (int i : hinges) {
    const Hinge& h = topology.hinges[i];
    const int v[4] = {h.i, h.j, h.k, h.l};
    const Eigen::Vector3d xs[4] = {Row(x, v[0]), Row(x, v[1]), Row(x, v[2]), Row(x, v[3])};
    const Eigen::Vector3d ys[4] = {Row(y, v[0]), Row(y, v[1]), Row(y, v[2]), Row(y, v[3])};
    const reference::HingeElement e = reference::HingeBending(xs, ys, reference::ElementOrder::kGradient);
    for (int a = 0; a < 4; ++a) {
      grad_x->segment<3>(3 * v[a]) += material.bending_weight * e.gradient.segment<3>(3 * a);
      grad_y->segment<3>(3 * v[a]) += material.bending_weight * e.gradient.segment<3>(12 + 3 * a);
    }
  }
}

}  // namespace internal
}  // namespace shellspace
