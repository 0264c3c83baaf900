#include "shellspace/dissipation.h"

#include <limits>
#include <string>

#include "shellspace/bending_cost.h"
#include "shellspace/membrane_cost.h"

namespace shellspace {

EnergySplit LocalDissipation::Sum() const {
  EnergySplit split;
  split.membrane = membrane.sum();
  split.bending = bending.sum();
  split.total = split.membrane + split.bending;
  return split;
}

Eigen::VectorXd LocalDissipation::Density() const { return total.cwiseQuotient(area); }

LocalDissipation FaceDissipation(const Topology& topology, const Positions& undeformed,
                                 const Positions& deformed, const Material& material) {
  material.Validate();
  if (undeformed.rows() != topology.num_vertices || deformed.rows() != topology.num_vertices) {
    throw Error("dissipation: shapes have " + std::to_string(undeformed.rows()) + " and " +
                std::to_string(deformed.rows()) + " vertices, the topology " +
                std::to_string(topology.num_vertices));
  }
  const double inf = std::numeric_limits<double>::infinity();
  const int n = topology.num_faces();
  auto x = [&](int v) { return undeformed.data() + 3 * v; };
  auto y = [&](int v) { return deformed.data() + 3 * v; };
  LocalDissipation out;
  out.area.resize(n);
  out.membrane.resize(n);
  out.bending = Eigen::VectorXd::Zero(n);
  // The residual code of ElasticEnergy (elastic_energy.cc), weight 1: 1/2 |r|^2 is
  // the element's energy.
  for (int f = 0; f < n; ++f) {
    const int a = topology.faces(f, 0), b = topology.faces(f, 1), c = topology.faces(f, 2);
    const MembraneRest<double> rest = ComputeMembraneRest(x(a), x(b), x(c));
    double r[4];
    out.area[f] = rest.area;
    out.membrane[f] = MembraneResiduals(rest, y(a), y(b), y(c), material.mu, material.lambda, 1.0, r)
                              ? 0.5 * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3])
                              : inf;
  }
  if (material.bending_weight > 0.0) {
    for (const Hinge& h : topology.hinges) {
      double r;
      const bool finite = HingeBendingResidual(DihedralAngle(x(h.i), x(h.j), x(h.k), x(h.l)),
                                               HingeStiffness(x(h.i), x(h.j), x(h.k), x(h.l)), y(h.i),
                                               y(h.j), y(h.k), y(h.l), material.bending_weight, &r);
      const double half = finite ? 0.25 * r * r : inf;
      out.bending[h.face0] += half;
      out.bending[h.face1] += half;
    }
  }
  out.total = out.membrane + out.bending;
  return out;
}

LocalDissipation VertexDissipation(const Topology& topology, const LocalDissipation& per_face) {
  const int n = topology.num_faces();
  if (per_face.area.size() != n || per_face.membrane.size() != n || per_face.bending.size() != n ||
      per_face.total.size() != n) {
    throw Error("dissipation: per-face values have " + std::to_string(per_face.area.size()) + " entries, the topology " +
                std::to_string(n) + " faces");
  }
  const int m = topology.num_vertices;
  LocalDissipation out;
  out.area = Eigen::VectorXd::Zero(m);
  out.membrane = Eigen::VectorXd::Zero(m);
  out.bending = Eigen::VectorXd::Zero(m);
  for (int f = 0; f < n; ++f) {
    for (int c = 0; c < 3; ++c) {
      const int v = topology.faces(f, c);
      out.area[v] += per_face.area[f] / 3.0;
      out.membrane[v] += per_face.membrane[f] / 3.0;
      out.bending[v] += per_face.bending[f] / 3.0;
    }
  }
  out.total = out.membrane + out.bending;
  return out;
}

}  // namespace shellspace
