#include "shellspace/path_energy.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "shellspace/bending_cost.h"
#include "shellspace/membrane_cost.h"
#include "shellspace/reference.h"

namespace shellspace {
namespace {

void CheckPath(const Topology& topology, const Path& path, const std::vector<bool>& fixed) {
  if (path.size() < 2) throw Error("path energy: a path needs at least 2 shapes, got " + std::to_string(path.size()));
  for (size_t k = 0; k < path.size(); ++k) {
    if (path[k].rows() != topology.num_vertices)
      throw Error("path energy: shape " + std::to_string(k) + " has " + std::to_string(path[k].rows()) +
                  " vertices, the topology " + std::to_string(topology.num_vertices));
  }
  if (!fixed.empty() && static_cast<int>(fixed.size()) != topology.num_vertices)
    throw Error("path energy: the fixed-vertex mask has the wrong size");
}

}  // namespace

double PathEulerLagrangeResidual(const Topology& topology, const Path& path, const Material& material,
                                 const std::vector<bool>& fixed) {
  CheckPath(topology, path, fixed);
  const int num_steps = static_cast<int>(path.size()) - 1;
  const reference::Selection gradients{true, true, true, false};
  double residual = 0.0;
  std::vector<reference::Derivatives> steps;
  for (int k = 1; k <= num_steps; ++k)
    steps.push_back(reference::ElasticEnergyDerivatives(topology, path[k - 1], path[k], material, gradients));
  for (int k = 1; k < num_steps; ++k) {
    const Eigen::VectorXd g = num_steps * (steps[k - 1].grad_deformed + steps[k].grad_undeformed);
    for (int v = 0; v < topology.num_vertices; ++v)
      if (fixed.empty() || !fixed[v]) residual = std::max(residual, g.segment<3>(3 * v).cwiseAbs().maxCoeff());
  }
  return residual;
}

Positions Blend(const Positions& a, const Positions& b, double t) { return (1.0 - t) * a + t * b; }

PathEnergyBlocks AddPathEnergy(ceres::Problem* problem, const Topology& topology, Path* path,
                               const Material& material, const PathEnergyOptions& options) {
  material.Validate();
  CheckPath(topology, *path, options.fixed);
  const int num_steps = static_cast<int>(path->size()) - 1;
  const double weight = num_steps;
  auto is_fixed = [&](int v) { return !options.fixed.empty() && options.fixed[v]; };
  auto all_fixed = [&](std::initializer_list<int> vertices) {
    return std::all_of(vertices.begin(), vertices.end(), is_fixed);
  };
  PathEnergyBlocks blocks;
  if (num_steps < 2) return blocks;  // no inner shape, nothing varies
  blocks.steps.resize(num_steps);
  for (int k = 1; k <= num_steps; ++k) {
    double* x = (*path)[k - 1].data();
    double* y = (*path)[k].data();
    auto px = [x](int v) { return x + 3 * v; };
    auto py = [y](int v) { return y + 3 * v; };
    ElasticEnergyBlocks& step = blocks.steps[k - 1];
    if (options.membrane) {
      for (int f = 0; f < topology.num_faces(); ++f) {
        const int a = topology.faces(f, 0), b = topology.faces(f, 1), c = topology.faces(f, 2);
        if (all_fixed({a, b, c})) continue;
        if (k == 1) {
          step.membrane.push_back(problem->AddResidualBlock(
              MembraneCostRest::Create(px(a), px(b), px(c), material.mu, material.lambda, weight), nullptr, py(a),
              py(b), py(c)));
        } else {
          step.membrane.push_back(problem->AddResidualBlock(
              MembraneCost::Create(material.mu, material.lambda, weight), nullptr, px(a), px(b), px(c), py(a), py(b),
              py(c)));
        }
      }
    }
    const double bending_weight = weight * material.bending_weight;
    if (options.bending && bending_weight > 0.0) {
      for (const Hinge& h : topology.hinges) {
        if (all_fixed({h.i, h.j, h.k, h.l})) continue;
        if (k == 1) {
          step.bending.push_back(problem->AddResidualBlock(
              HingeBendingCostRest::Create(px(h.i), px(h.j), px(h.k), px(h.l), bending_weight), nullptr, py(h.i),
              py(h.j), py(h.k), py(h.l)));
        } else {
          step.bending.push_back(problem->AddResidualBlock(HingeBendingCost::Create(bending_weight), nullptr,
                                                           px(h.i), px(h.j), px(h.k), px(h.l), py(h.i), py(h.j),
                                                           py(h.k), py(h.l)));
        }
      }
    }
  }
  // s_K is data.
  for (int v = 0; v < topology.num_vertices; ++v) {
    double* block = (*path)[num_steps].data() + 3 * v;
    if (problem->HasParameterBlock(block)) problem->SetParameterBlockConstant(block);
  }
  for (int k = 1; k < num_steps; ++k) {
    blocks.dofs.push_back(ChooseVertexDofs(topology, (*path)[k], options.fixed, options.remove_gauge));
    ApplyVertexDofs(blocks.dofs.back(), (*path)[k].data(), problem);
    blocks.num_free_coordinates += blocks.dofs.back().num_dofs;
  }
  return blocks;
}

PathEnergySummary EvaluatePathEnergy(const Topology& topology, const Path& path, const Material& material) {
  CheckPath(topology, path, {});
  PathEnergySummary summary;
  const int num_steps = static_cast<int>(path.size()) - 1;
  for (int k = 1; k <= num_steps; ++k) {
    summary.steps.push_back(ElasticEnergy(topology, path[k - 1], path[k], material));
    summary.energy += num_steps * summary.steps.back().total;
    // W >= 0; rounding can leave -1e-16 where two shapes are congruent.
    summary.length += std::sqrt(std::max(summary.steps.back().total, 0.0));
  }
  return summary;
}

}  // namespace shellspace
