#include "shellspace/path_energy.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "shellspace/bending_cost.h"
#include "shellspace/membrane_cost.h"
#include "model/model_reduction.h"
#include "core/parallel.h"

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
                                 const std::vector<bool>& fixed, int num_threads) {
  material.Validate();
  CheckPath(topology, path, fixed);
  const int num_steps = static_cast<int>(path.size()) - 1;
  if (num_steps < 2) return 0.0;
  // Elements whose vertices are all fixed contribute only to excluded entries.
  const internal::ActiveModel model =
      internal::FindActiveModel(topology, fixed, true, material.bending_weight > 0.0);
  const Eigen::Index n = 3 * static_cast<Eigen::Index>(topology.num_vertices);
  std::vector<Eigen::VectorXd> grad_undeformed(num_steps + 1), grad_deformed(num_steps + 1);
  internal::ForEachOnThreads(num_threads, num_steps, [&](int step) {
    const int k = step + 1;
    grad_undeformed[k] = Eigen::VectorXd::Zero(n);
    grad_deformed[k] = Eigen::VectorXd::Zero(n);
    internal::AddElementGradients(topology, path[k - 1], path[k], material, model.faces, model.hinges,
                                  &grad_undeformed[k], &grad_deformed[k]);
  });
  double residual = 0.0;
  for (int k = 1; k < num_steps; ++k) {
    const Eigen::VectorXd g = num_steps * (grad_deformed[k] + grad_undeformed[k + 1]);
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
  const double bending_weight = weight * material.bending_weight;
  const bool bending = options.bending && bending_weight > 0.0;
  PathEnergyBlocks blocks;
  if (num_steps < 2) return blocks;  // no inner shape, nothing varies
  const internal::ActiveModel model =
      internal::FindActiveModel(topology, options.fixed, options.membrane, bending, options.reduce_model);
  blocks.steps.resize(num_steps);
  for (int k = 1; k <= num_steps; ++k) {
    double* x = (*path)[k - 1].data();
    double* y = (*path)[k].data();
    auto px = [x](int v) { return x + 3 * v; };
    auto py = [y](int v) { return y + 3 * v; };
    ElasticEnergyBlocks& step = blocks.steps[k - 1];
    step.membrane.reserve(model.faces.size());
    for (int f : model.faces) {
      const int a = topology.faces(f, 0), b = topology.faces(f, 1), c = topology.faces(f, 2);
      if (k == 1) {  // s_0 is data: the functor with its rest quantities precomputed
        step.membrane.push_back(problem->AddResidualBlock(
            MembraneCostRest::Create(px(a), px(b), px(c), material.mu, material.lambda, weight), nullptr, py(a),
            py(b), py(c)));
      } else {
        step.membrane.push_back(problem->AddResidualBlock(MembraneCost::Create(material.mu, material.lambda, weight),
                                                          nullptr, px(a), px(b), px(c), py(a), py(b), py(c)));
      }
    }
    step.bending.reserve(model.hinges.size());
    for (int e : model.hinges) {
      const Hinge& h = topology.hinges[e];
      if (k == 1) {
        step.bending.push_back(problem->AddResidualBlock(
            HingeBendingCostRest::Create(px(h.i), px(h.j), px(h.k), px(h.l), bending_weight), nullptr, py(h.i),
            py(h.j), py(h.k), py(h.l)));
      } else {
        step.bending.push_back(problem->AddResidualBlock(HingeBendingCost::Create(bending_weight), nullptr, px(h.i),
                                                         px(h.j), px(h.k), px(h.l), py(h.i), py(h.j), py(h.k),
                                                         py(h.l)));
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
  blocks.modelled = internal::PathModelSize(model, num_steps, blocks.dofs);
  blocks.full = internal::FullPathModelSize(topology, num_steps, options.membrane, bending);
  return blocks;
}

PathEnergySummary EvaluatePathEnergy(const Topology& topology, const Path& path, const Material& material,
                                     int num_threads) {
  CheckPath(topology, path, {});
  PathEnergySummary summary;
  const int num_steps = static_cast<int>(path.size()) - 1;
  summary.steps.resize(num_steps);
  internal::ForEachOnThreads(num_threads, num_steps, [&](int step) {
    summary.steps[step] = ElasticEnergy(topology, path[step], path[step + 1], material);
  });
  for (int k = 1; k <= num_steps; ++k) {
    summary.energy += num_steps * summary.steps[k - 1].total;
    // W >= 0; rounding can leave -1e-16 where two shapes are congruent.
    summary.length += std::sqrt(std::max(summary.steps[k - 1].total, 0.0));
  }
  return summary;
}

}  // namespace shellspace
