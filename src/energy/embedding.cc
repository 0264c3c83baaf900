#include "shellspace/embedding.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <unordered_set>
#include <utility>

#include "shellspace/bending_cost.h"
#include "shellspace/membrane_cost.h"
#include "model/model_reduction.h"

namespace shellspace {
namespace {

// A functor over (undeformed, deformed) vertex blocks turned into one over the
// undeformed blocks only, with the N deformed vertices held as data (copied). The
// overload taking 3 vertex blocks serves the membrane (N = 3), the one taking 4 the
// hinges (N = 4); AutoDiffCostFunction instantiates only the one it calls.
template <typename Cost, int N>
class DeformedAsData {
 public:
  DeformedAsData(const Cost& cost, const std::array<const double*, N>& deformed) : cost_(cost) {
    for (int i = 0; i < N; ++i)
      for (int c = 0; c < 3; ++c) deformed_[i][c] = deformed[i][c];
  }

  template <typename T>
  bool operator()(const T* x0, const T* x1, const T* x2, T* residuals) const {
    const auto y = Deformed<T>();
    return cost_(x0, x1, x2, y[0].data(), y[1].data(), y[2].data(), residuals);
  }
  template <typename T>
  bool operator()(const T* x0, const T* x1, const T* x2, const T* x3, T* residuals) const {
    const auto y = Deformed<T>();
    return cost_(x0, x1, x2, x3, y[0].data(), y[1].data(), y[2].data(), y[3].data(), residuals);
  }

 private:
  template <typename T>
  std::array<std::array<T, 3>, N> Deformed() const {
    std::array<std::array<T, 3>, N> y;
    for (int i = 0; i < N; ++i)
      for (int c = 0; c < 3; ++c) y[i][c] = internal::Constant<T>(deformed_[i][c]);
    return y;
  }

  Cost cost_;
  std::array<std::array<double, 3>, N> deformed_;
};

// The chosen element indices: all of [0, count) or the given list, checked.
std::vector<int> ChosenIndices(const std::optional<std::vector<int>>& chosen, int count, const char* what) {
  std::vector<int> indices;
  if (!chosen) {
    indices.resize(count);
    for (int i = 0; i < count; ++i) indices[i] = i;
    return indices;
  }
  std::vector<bool> seen(count, false);
  for (int i : *chosen) {
    if (i < 0 || i >= count)
      throw Error(std::string("elastic terms: ") + what + " index " + std::to_string(i) + " out of range [0, " +
                  std::to_string(count) + ")");
    if (seen[i]) throw Error(std::string("elastic terms: ") + what + " " + std::to_string(i) + " listed twice");
    seen[i] = true;
  }
  return *chosen;
}

// Removes the blocks, then the new parameter blocks nothing uses any more.
void RemoveBlocks(ceres::Problem* problem, const std::vector<const ElasticTerms*>& terms) {
  std::vector<double*> candidates;
  for (const ElasticTerms* t : terms) {
    for (ceres::ResidualBlockId id : t->blocks.membrane) problem->RemoveResidualBlock(id);
    for (ceres::ResidualBlockId id : t->blocks.bending) problem->RemoveResidualBlock(id);
    candidates.insert(candidates.end(), t->new_parameter_blocks.begin(), t->new_parameter_blocks.end());
  }
  if (candidates.empty()) return;
  std::unordered_set<const double*> used;
  std::vector<ceres::ResidualBlockId> remaining;
  problem->GetResidualBlocks(&remaining);
  std::vector<double*> parameters;
  for (ceres::ResidualBlockId id : remaining) {
    problem->GetParameterBlocksForResidualBlock(id, &parameters);
    used.insert(parameters.begin(), parameters.end());
  }
  for (double* block : candidates)
    if (problem->HasParameterBlock(block) && used.count(block) == 0) problem->RemoveParameterBlock(block);
}

}  // namespace

ElementSubset ElementsTouchingVertices(const Topology& topology, const std::vector<bool>& vertices) {
  if (static_cast<int>(vertices.size()) != topology.num_vertices)
    throw Error("elements touching vertices: the mask has " + std::to_string(vertices.size()) +
                " entries, the topology " + std::to_string(topology.num_vertices) + " vertices");
  // The elements a computation with the other vertices fixed keeps.
  std::vector<bool> others(vertices.size());
  for (size_t v = 0; v < vertices.size(); ++v) others[v] = !vertices[v];
  internal::ActiveModel model = internal::FindActiveModel(topology, others, true, true);
  return ElementSubset{std::move(model.faces), std::move(model.hinges)};
}

ElasticTerms AddElasticTerms(ceres::Problem* problem, const Topology& topology, double* undeformed,
                             double* deformed, const Material& material, const ElasticTermsOptions& options) {
  material.Validate();
  if (problem == nullptr || undeformed == nullptr || deformed == nullptr)
    throw Error("elastic terms: null problem or shape pointer");
  if (!(options.weight > 0.0) || !std::isfinite(options.weight))
    throw Error("elastic energy: weight must be > 0");
  const double bending_weight = material.bending_weight * options.weight;
  ElasticTerms terms;
  terms.weight = options.weight;
  if (options.membrane) terms.faces = ChosenIndices(options.faces, topology.num_faces(), "face");
  if (options.bending && bending_weight > 0.0)
    terms.hinges = ChosenIndices(options.hinges, static_cast<int>(topology.hinges.size()), "hinge");

  const bool vary_undeformed = options.variables != ShapeVariables::kDeformed;
  const bool vary_deformed = options.variables != ShapeVariables::kUndeformed;
  // Record the vertex blocks the problem does not have yet, and refuse arrays that the
  // problem already holds in blocks of another size (Ceres would abort on the alias).
  std::vector<bool> touched(topology.num_vertices, false);
  for (int f : terms.faces)
    for (int c = 0; c < 3; ++c) touched[topology.faces(f, c)] = true;
  for (int h : terms.hinges) {
    const Hinge& e = topology.hinges[h];
    touched[e.i] = touched[e.j] = touched[e.k] = touched[e.l] = true;
  }
  for (double* shape : {vary_undeformed ? undeformed : nullptr, vary_deformed ? deformed : nullptr}) {
    if (shape == nullptr) continue;
    for (int v = 0; v < topology.num_vertices; ++v) {
      if (!touched[v]) continue;
      double* block = shape + 3 * v;
      if (!problem->HasParameterBlock(block)) {
        terms.new_parameter_blocks.push_back(block);
      } else if (problem->ParameterBlockSize(block) != 3) {
        throw Error("elastic terms: vertex " + std::to_string(v) + " is a parameter block of size " +
                    std::to_string(problem->ParameterBlockSize(block)) + ", not 3");
      }
    }
  }

  auto x = [undeformed](int v) { return undeformed + 3 * v; };
  auto y = [deformed](int v) { return deformed + 3 * v; };
  const double mu = material.mu, lambda = material.lambda, weight = options.weight;
  terms.blocks.membrane.reserve(terms.faces.size());
  for (int f : terms.faces) {
    const int a = topology.faces(f, 0), b = topology.faces(f, 1), c = topology.faces(f, 2);
    ceres::LossFunction* loss = options.membrane_loss;
    ceres::ResidualBlockId id = nullptr;
    switch (options.variables) {
      case ShapeVariables::kDeformed:
        id = problem->AddResidualBlock(MembraneCostRest::Create(x(a), x(b), x(c), mu, lambda, weight), loss, y(a),
                                       y(b), y(c));
        break;
      case ShapeVariables::kUndeformed:
        id = problem->AddResidualBlock(
            new ceres::AutoDiffCostFunction<DeformedAsData<MembraneCost, 3>, MembraneCost::kNumResiduals, 3, 3, 3>(
                new DeformedAsData<MembraneCost, 3>(MembraneCost(mu, lambda, weight), {y(a), y(b), y(c)})),
            loss, x(a), x(b), x(c));
        break;
      case ShapeVariables::kBoth:
        id = problem->AddResidualBlock(MembraneCost::Create(mu, lambda, weight), loss, x(a), x(b), x(c), y(a), y(b),
                                       y(c));
        break;
    }
    terms.blocks.membrane.push_back(id);
  }
  terms.blocks.bending.reserve(terms.hinges.size());
  for (int h : terms.hinges) {
    const Hinge& e = topology.hinges[h];
    ceres::LossFunction* loss = options.bending_loss;
    ceres::ResidualBlockId id = nullptr;
    switch (options.variables) {
      case ShapeVariables::kDeformed:
        id = problem->AddResidualBlock(HingeBendingCostRest::Create(x(e.i), x(e.j), x(e.k), x(e.l), bending_weight),
                                       loss, y(e.i), y(e.j), y(e.k), y(e.l));
        break;
      case ShapeVariables::kUndeformed:
        id = problem->AddResidualBlock(
            new ceres::AutoDiffCostFunction<DeformedAsData<HingeBendingCost, 4>, HingeBendingCost::kNumResiduals, 3,
                                            3, 3, 3>(new DeformedAsData<HingeBendingCost, 4>(
                HingeBendingCost(bending_weight), {y(e.i), y(e.j), y(e.k), y(e.l)})),
            loss, x(e.i), x(e.j), x(e.k), x(e.l));
        break;
      case ShapeVariables::kBoth:
        id = problem->AddResidualBlock(HingeBendingCost::Create(bending_weight), loss, x(e.i), x(e.j), x(e.k), x(e.l),
                                       y(e.i), y(e.j), y(e.k), y(e.l));
        break;
    }
    terms.blocks.bending.push_back(id);
  }
  return terms;
}

ElasticTermsValue EvaluateElasticTerms(const ceres::Problem& problem, const ElasticTerms& terms) {
  const double inf = std::numeric_limits<double>::infinity();
  ElasticTermsValue value;
  auto accumulate = [&](const std::vector<ceres::ResidualBlockId>& ids, double* energy, double* cost) {
    for (ceres::ResidualBlockId id : ids) {
      double plain = 0.0;
      if (!problem.EvaluateResidualBlock(id, false, &plain, nullptr, nullptr)) plain = inf;
      double robust = plain;
      if (problem.GetLossFunctionForResidualBlock(id) != nullptr &&
          !problem.EvaluateResidualBlock(id, true, &robust, nullptr, nullptr))
        robust = inf;
      *energy += plain;
      *cost += robust;
    }
    *energy /= terms.weight;
  };
  accumulate(terms.blocks.membrane, &value.energy.membrane, &value.cost.membrane);
  accumulate(terms.blocks.bending, &value.energy.bending, &value.cost.bending);
  value.energy.total = value.energy.membrane + value.energy.bending;
  value.cost.total = value.cost.membrane + value.cost.bending;
  return value;
}

void RemoveTerms(ceres::Problem* problem, const ElasticTerms& terms) { RemoveBlocks(problem, {&terms}); }

PathTerms AddPathTerms(ceres::Problem* problem, const Topology& topology, const std::vector<double*>& shapes,
                       const Material& material, const PathTermsOptions& options) {
  const int num_shapes = static_cast<int>(shapes.size());
  if (num_shapes < 2) throw Error("path terms: a path needs at least 2 shapes, got " + std::to_string(num_shapes));
  std::vector<bool> variable = options.variable;
  if (variable.empty()) {
    variable.assign(num_shapes, true);
    variable.front() = variable.back() = false;
  }
  if (static_cast<int>(variable.size()) != num_shapes)
    throw Error("path terms: the variable mask has " + std::to_string(variable.size()) + " entries for " +
                std::to_string(num_shapes) + " shapes");
  const int num_steps = num_shapes - 1;
  for (int k = 1; k <= num_steps; ++k) {
    if (!variable[k - 1] && !variable[k])
      throw Error("path terms: step " + std::to_string(k) + " joins two data shapes (its energy is a constant)");
  }
  ElasticTermsOptions step;
  step.weight = num_steps;
  step.membrane = options.membrane;
  step.bending = options.bending;
  step.faces = options.faces;
  step.hinges = options.hinges;
  step.membrane_loss = options.membrane_loss;
  step.bending_loss = options.bending_loss;
  PathTerms terms;
  try {
    for (int k = 1; k <= num_steps; ++k) {
      step.variables = !variable[k - 1] ? ShapeVariables::kDeformed
                       : !variable[k]   ? ShapeVariables::kUndeformed
                                        : ShapeVariables::kBoth;
      terms.steps.push_back(AddElasticTerms(problem, topology, shapes[k - 1], shapes[k], material, step));
    }
  } catch (...) {
    RemoveTerms(problem, terms);  // nothing half-added
    throw;
  }
  return terms;
}

PathEnergySummary EvaluatePathTerms(const ceres::Problem& problem, const PathTerms& terms) {
  PathEnergySummary summary;
  for (const ElasticTerms& step : terms.steps) {
    summary.steps.push_back(EvaluateElasticTerms(problem, step).energy);
    summary.energy += step.weight * summary.steps.back().total;
    summary.length += std::sqrt(std::max(summary.steps.back().total, 0.0));
  }
  return summary;
}

void RemoveTerms(ceres::Problem* problem, const PathTerms& terms) {
  std::vector<const ElasticTerms*> steps;
  for (const ElasticTerms& step : terms.steps) steps.push_back(&step);
  RemoveBlocks(problem, steps);
}

}  // namespace shellspace
