#include "shellspace/elastic_energy.h"

#include <array>
#include <limits>
#include <string>

#include "shellspace/bending_cost.h"
#include "shellspace/element_derivatives.h"
#include "shellspace/embedding.h"
#include "shellspace/membrane_cost.h"
#include "energy/element_energy.h"

namespace shellspace {
namespace {

void CheckSizes(const Topology& topology, Eigen::Index undeformed_rows, Eigen::Index deformed_rows) {
  if (undeformed_rows != topology.num_vertices || deformed_rows != topology.num_vertices) {
    throw Error("elastic energy: shapes have " + std::to_string(undeformed_rows) + " and " +
                std::to_string(deformed_rows) + " vertices, the topology " +
                std::to_string(topology.num_vertices));
  }
}

// Scatters one element's derivatives into the global triplet lists. The element's
// unknowns are kNumVertices undeformed vertices, then the same deformed vertices.
template <int kNumVertices>
struct ElementScatter {
  const std::array<int, kNumVertices>& vertices;
  ElasticEnergyDerivatives* out;
  std::vector<Eigen::Triplet<double>>* uu;
  std::vector<Eigen::Triplet<double>>* dd;
  std::vector<Eigen::Triplet<double>>* ud;

  template <typename Derivatives>
  void operator()(const Derivatives& d) const {
    constexpr int n = 3 * kNumVertices;
    auto global = [this](int local) { return 3 * vertices[(local % n) / 3] + local % 3; };
    for (int r = 0; r < 2 * n; ++r) {
      (r < n ? out->grad_undeformed : out->grad_deformed)[global(r)] += d.gradient[r];
      for (int c = 0; c < 2 * n; ++c) {
        if (r < n && c < n) uu->emplace_back(global(r), global(c), d.hessian(r, c));
        if (r >= n && c >= n) dd->emplace_back(global(r), global(c), d.hessian(r, c));
        if (r < n && c >= n) ud->emplace_back(global(r), global(c), d.hessian(r, c));
      }
    }
  }
};

}  // namespace

ElasticEnergyBlocks AddElasticEnergy(ceres::Problem* problem, const Topology& topology,
                                     double* undeformed, double* deformed,
                                     const Material& material,
                                     const ElasticEnergyOptions& options) {
  // One place builds the residual blocks: the embedding layer (embedding.h).
  ElasticTermsOptions terms;
  terms.weight = options.weight;
  terms.variables = options.undeformed_constant ? ShapeVariables::kDeformed : ShapeVariables::kBoth;
  terms.membrane = options.membrane;
  terms.bending = options.bending;
  return AddElasticTerms(problem, topology, undeformed, deformed, material, terms).blocks;
}

EnergySplit ElasticEnergy(const Topology& topology, const Positions& undeformed,
                          const Positions& deformed, const Material& material) {
  return ElasticEnergy(topology, undeformed, deformed, material, ElasticEnergyOptions());
}

EnergySplit ElasticEnergy(const Topology& topology, const Positions& undeformed,
                          const Positions& deformed, const Material& material,
                          const ElasticEnergyOptions& options) {
  material.Validate();
  if (!(options.weight > 0.0)) throw Error("elastic energy: weight must be > 0");
  CheckSizes(topology, undeformed.rows(), deformed.rows());
  // Residuals are scaled so that 1/2 |r|^2 is the energy (weight 1).
  EnergySplit split;
  for (int f = 0; options.membrane && f < topology.num_faces(); ++f) {
    double energy = 0.0;
    if (!internal::FaceMembraneEnergy(topology, f, undeformed, deformed, material, &energy)) {
      split.membrane = std::numeric_limits<double>::infinity();
      break;
    }
    split.membrane += energy;
  }
  if (options.bending && material.bending_weight > 0.0) {
    for (const Hinge& h : topology.hinges) {
      double energy = 0.0;
      internal::HingeBendingEnergy(h, undeformed, deformed, material, &energy);
      split.bending += energy;
    }
  }
  split.membrane *= options.weight;
  split.bending *= options.weight;
  split.total = split.membrane + split.bending;
  return split;
}

ElasticEnergyDerivatives AutodiffElasticEnergyDerivatives(const Topology& topology,
                                                          const Positions& undeformed,
                                                          const Positions& deformed,
                                                          const Material& material) {
  material.Validate();
  CheckSizes(topology, undeformed.rows(), deformed.rows());
  const int n = 3 * topology.num_vertices;
  ElasticEnergyDerivatives out;
  out.grad_undeformed = Eigen::VectorXd::Zero(n);
  out.grad_deformed = Eigen::VectorXd::Zero(n);
  std::vector<Eigen::Triplet<double>> uu, dd, ud;
  auto x = [&](int v) { return undeformed.data() + 3 * v; };
  auto y = [&](int v) { return deformed.data() + 3 * v; };
  const MembraneCost membrane(material.mu, material.lambda);
  for (int f = 0; f < topology.num_faces(); ++f) {
    const std::array<int, 3> v = {topology.faces(f, 0), topology.faces(f, 1), topology.faces(f, 2)};
    const auto d = ComputeElementDerivatives<MembraneCost::kNumResiduals, 6>(
        membrane, {x(v[0]), x(v[1]), x(v[2]), y(v[0]), y(v[1]), y(v[2])});
    if (!d.ok) throw Error("elastic energy: face " + std::to_string(f) + " is degenerate");
    out.energy.membrane += d.cost;
    ElementScatter<3>{v, &out, &uu, &dd, &ud}(d);
  }
  if (material.bending_weight > 0.0) {
    const HingeBendingCost bending(material.bending_weight);
    for (const Hinge& h : topology.hinges) {
      const std::array<int, 4> v = {h.i, h.j, h.k, h.l};
      const auto d = ComputeElementDerivatives<HingeBendingCost::kNumResiduals, 8>(
          bending, {x(h.i), x(h.j), x(h.k), x(h.l), y(h.i), y(h.j), y(h.k), y(h.l)});
      if (!d.ok) throw Error("elastic energy: hinge (" + std::to_string(h.i) + ", " + std::to_string(h.j) + ") is degenerate");
      out.energy.bending += d.cost;
      ElementScatter<4>{v, &out, &uu, &dd, &ud}(d);
    }
  }
  out.energy.total = out.energy.membrane + out.energy.bending;
  auto build = [n](const std::vector<Eigen::Triplet<double>>& t) {
    Eigen::SparseMatrix<double> m(n, n);
    m.setFromTriplets(t.begin(), t.end());
    return m;
  };
  out.hess_undeformed = build(uu);
  out.hess_deformed = build(dd);
  out.hess_mixed = build(ud);
  return out;
}

}  // namespace shellspace
