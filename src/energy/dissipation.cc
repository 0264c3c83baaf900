#include "shellspace/dissipation.h"

#include <limits>
#include <string>

#include "energy/element_energy.h"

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
  LocalDissipation out;
  out.area.resize(n);
  out.membrane.resize(n);
  out.bending = Eigen::VectorXd::Zero(n);
  // The element energies of ElasticEnergy (element_energy.h).
  for (int f = 0; f < n; ++f) {
    double energy = 0.0;
    out.membrane[f] = internal::FaceMembraneEnergy(topology, f, undeformed, deformed, material, &energy, &out.area[f])
                          ? energy
                          : inf;
  }
  if (material.bending_weight > 0.0) {
    for (const Hinge& h : topology.hinges) {
      double energy = 0.0;
      const double half =
          internal::HingeBendingEnergy(h, undeformed, deformed, material, &energy) ? 0.5 * energy : inf;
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
