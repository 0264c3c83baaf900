// Modelling only what a computation needs (src/model/model_reduction.h): with a large
// fixed region the reduced model has fewer variables and blocks, exactly those that
// touch a free vertex, and gives the full model's path; terms that are off or have
// weight 0 add no blocks; the reduced Euler-Lagrange residual and the term-selected
// energy agree with independent whole-mesh evaluations.
#include <algorithm>
#include <cmath>
#include <memory>
#include <random>
#include <set>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/interpolation.h"
#include "shellspace/path_energy.h"
#include "shellspace/procedural.h"
#include "shellspace/reference.h"
#include "shellspace/topology.h"
#include "test_util.h"

namespace shellspace {
namespace {

struct Case {
  Topology topology;
  Positions a, b;
  Material material{1.0, 1.0, 1e-2};
};

// A 127-vertex hexagon (radius 1) and a bump on it.
Case Hexagon() {
  const TriangleMesh hexagon = MakeHexagon(6);
  return {Topology::FromFaces(hexagon.faces, hexagon.vertices.rows()), hexagon.vertices,
          AddBump(hexagon.vertices, 0.3, 0.6)};
}

// Fixed: every vertex farther than `radius` from the origin (the centre is free).
std::vector<bool> FixedOutside(const Case& c, double radius) {
  std::vector<bool> fixed(c.topology.num_vertices);
  for (int v = 0; v < c.topology.num_vertices; ++v) fixed[v] = c.a.row(v).head<2>().norm() > radius;
  return fixed;
}

// Elements that touch a free vertex, counted directly.
std::pair<int, int> ElementsTouchingFree(const Topology& t, const std::vector<bool>& fixed) {
  int faces = 0, hinges = 0;
  for (int f = 0; f < t.num_faces(); ++f)
    faces += !fixed[t.faces(f, 0)] || !fixed[t.faces(f, 1)] || !fixed[t.faces(f, 2)];
  for (const Hinge& h : t.hinges) hinges += !fixed[h.i] || !fixed[h.j] || !fixed[h.k] || !fixed[h.l];
  return {faces, hinges};
}

double MaxDistance(const Path& p, const Path& q) {
  double d = 0;
  for (size_t k = 0; k < p.size(); ++k) d = std::max(d, (p[k] - q[k]).rowwise().norm().maxCoeff());
  return d;
}

TEST(ModelReduction, ReducedAndFullInterpolationGiveTheSamePathWithFewerBlocks) {
  const Case c = Hexagon();
  const std::vector<bool> fixed = FixedOutside(c, 0.45);
  const int num_free = static_cast<int>(std::count(fixed.begin(), fixed.end(), false));
  ASSERT_GT(num_free, 10);
  ASSERT_LT(num_free, c.topology.num_vertices / 3);  // a large fixed region
  const auto [faces, hinges] = ElementsTouchingFree(c.topology, fixed);
  const int K = 3;
  for (InterpolationSolver solver : {InterpolationSolver::kNewton, InterpolationSolver::kCeresTrustRegion}) {
    InterpolationOptions options;
    options.solver = solver;
    options.fixed.mask = fixed;
    // Tight: Newton reaches 1e-12 of the blend's EL residual; Ceres' Gauss-Newton
    // steps stall at an EL residual of 1.4e-11 (1e-9 of the blend's) here.
    const bool newton = solver == InterpolationSolver::kNewton;
    options.relative_tolerance = newton ? 1e-12 : 1e-8;
    InterpolationReport reduced_report, full_report;
    const Path reduced = Interpolate(c.topology, c.a, c.b, K, c.material, options, &reduced_report);
    options.reduce_model = false;
    const Path full = Interpolate(c.topology, c.a, c.b, K, c.material, options, &full_report);
    ASSERT_TRUE(reduced_report.converged && full_report.converged) << reduced_report.message << full_report.message;
    // The same path and energy.
    EXPECT_LT(MaxDistance(reduced, full), newton ? 1e-9 : 1e-7);
    EXPECT_NEAR(reduced_report.path_energy, full_report.path_energy, 1e-12 * full_report.path_energy);
    // The reported sizes: blocks only for elements touching a free vertex, in every
    // step; the full model has every element; both have the same free coordinates.
    EXPECT_EQ(reduced_report.modelled.membrane_blocks, K * faces);
    EXPECT_EQ(reduced_report.modelled.bending_blocks, K * hinges);
    EXPECT_EQ(full_report.modelled.membrane_blocks, K * c.topology.num_faces());
    EXPECT_EQ(full_report.modelled.bending_blocks, K * static_cast<long long>(c.topology.hinges.size()));
    EXPECT_EQ(reduced_report.full.membrane_blocks, full_report.modelled.membrane_blocks);
    EXPECT_EQ(reduced_report.modelled.variables, 3 * num_free * (K - 1));  // fixed vertices fix the gauge
    EXPECT_EQ(reduced_report.modelled.variables, full_report.modelled.variables);
    EXPECT_EQ(reduced_report.full.variables, 3LL * c.topology.num_vertices * (K - 1));
    EXPECT_LT(reduced_report.modelled.vertices, reduced_report.full.vertices);
    EXPECT_LT(2 * reduced_report.modelled.membrane_blocks, reduced_report.full.membrane_blocks);
  }
}

TEST(ModelReduction, CeresProblemHasOnlyTheBlocksItNeeds) {
  const Case c = Hexagon();
  const std::vector<bool> fixed = FixedOutside(c, 0.45);
  const auto [faces, hinges] = ElementsTouchingFree(c.topology, fixed);
  const int K = 2;
  std::mt19937 rng(3);
  Path path = {c.a, testing::Perturb(Blend(c.a, c.b, 0.5), 1e-3, &rng), c.b};
  for (int v = 0; v < c.topology.num_vertices; ++v)
    if (fixed[v]) path[1].row(v) = Blend(c.a, c.b, 0.5).row(v);
  PathEnergyOptions options;
  options.fixed = fixed;
  std::vector<std::unique_ptr<Path>> storage;  // the problems' memory, outlives them
  auto cost = [&](const PathEnergyOptions& o, const Path& p, PathEnergyBlocks* blocks, ceres::Problem* problem) {
    storage.push_back(std::make_unique<Path>(p));
    Path* memory = storage.back().get();
    *blocks = AddPathEnergy(problem, c.topology, memory, c.material, o);
    double value = 0;
    problem->Evaluate(ceres::Problem::EvaluateOptions(), &value, nullptr, nullptr, nullptr);
    return std::make_pair(value, memory);
  };
  ceres::Problem reduced_problem, full_problem, p2, p3;
  PathEnergyBlocks reduced_blocks, full_blocks;
  const auto [reduced_cost, reduced_memory] = cost(options, path, &reduced_blocks, &reduced_problem);
  PathEnergyOptions full_options = options;
  full_options.reduce_model = false;
  const auto [full_cost, full_memory] = cost(full_options, path, &full_blocks, &full_problem);
  EXPECT_EQ(reduced_problem.NumResidualBlocks(), K * (faces + hinges));
  EXPECT_EQ(reduced_blocks.modelled.membrane_blocks + reduced_blocks.modelled.bending_blocks,
            reduced_problem.NumResidualBlocks());
  EXPECT_EQ(full_problem.NumResidualBlocks(),
            K * (c.topology.num_faces() + static_cast<int>(c.topology.hinges.size())));
  // The full model's cost is E; the reduced one's differs by a constant (the left-out
  // elements only read fixed vertices): the same after moving the free vertices.
  const double energy = EvaluatePathEnergy(c.topology, path, c.material).energy;
  EXPECT_NEAR(full_cost, energy, 1e-12 * energy);
  Path moved = path;
  for (int v = 0; v < c.topology.num_vertices; ++v)
    if (!fixed[v]) moved[1].row(v) += Eigen::RowVector3d(0.01, -0.02, 0.03) * std::sin(v);
  PathEnergyBlocks b2, b3;
  const double reduced_moved = cost(options, moved, &b2, &p2).first;
  const double full_moved = cost(full_options, moved, &b3, &p3).first;
  EXPECT_GT(std::abs(full_moved - full_cost), 1e-6);
  EXPECT_NEAR(full_moved - reduced_moved, full_cost - reduced_cost, 1e-12 * energy);
  // A fixed vertex far from the free region has no parameter block at all.
  int far = -1;
  for (int v = 0; v < c.topology.num_vertices; ++v)
    if (c.a.row(v).head<2>().norm() > 0.9) far = v;
  ASSERT_GE(far, 0);
  EXPECT_FALSE(reduced_problem.HasParameterBlock(reduced_memory->at(1).data() + 3 * far));
  EXPECT_TRUE(full_problem.HasParameterBlock(full_memory->at(1).data() + 3 * far));
}

TEST(ModelReduction, TermsThatAreOffAddNoBlocks) {
  const Case c = Hexagon();
  Path path = {c.a, Blend(c.a, c.b, 0.5), c.b};
  const int K = 2;
  const int F = c.topology.num_faces(), H = static_cast<int>(c.topology.hinges.size());
  struct Variant {
    bool membrane, bending;
    double eta;
    int membrane_blocks, bending_blocks;
  };
  for (const Variant& v : {Variant{true, false, 1e-2, K * F, 0}, Variant{true, true, 0.0, K * F, 0},
                           Variant{false, true, 1e-2, 0, K * H}, Variant{true, true, 1e-2, K * F, K * H}}) {
    Path memory = path;
    ceres::Problem problem;
    PathEnergyOptions options;
    options.membrane = v.membrane;
    options.bending = v.bending;
    const PathEnergyBlocks blocks =
        AddPathEnergy(&problem, c.topology, &memory, Material{1.0, 1.0, v.eta}, options);
    EXPECT_EQ(problem.NumResidualBlocks(), v.membrane_blocks + v.bending_blocks);
    EXPECT_EQ(blocks.modelled.membrane_blocks, v.membrane_blocks);
    EXPECT_EQ(blocks.modelled.bending_blocks, v.bending_blocks);
    EXPECT_EQ(static_cast<int>(blocks.steps[0].membrane.size()), v.membrane_blocks / K);
    EXPECT_EQ(static_cast<int>(blocks.steps[1].bending.size()), v.bending_blocks / K);
  }
}

TEST(ModelReduction, EnergyOfChosenTermsAndReducedEulerLagrangeResidual) {
  const Case c = Hexagon();
  const EnergySplit both = ElasticEnergy(c.topology, c.a, c.b, c.material);
  ElasticEnergyOptions options;
  options.membrane = false;
  const EnergySplit bending = ElasticEnergy(c.topology, c.a, c.b, c.material, options);
  EXPECT_EQ(bending.membrane, 0.0);
  EXPECT_EQ(bending.bending, both.bending);
  options.membrane = true;
  options.bending = false;
  const EnergySplit membrane = ElasticEnergy(c.topology, c.a, c.b, c.material, options);
  EXPECT_EQ(membrane.bending, 0.0);
  EXPECT_EQ(membrane.membrane, both.membrane);
  EXPECT_GT(both.bending, 0.0);

  // The Euler-Lagrange residual with a fixed region evaluates only the elements that
  // touch free vertices; the whole-mesh reference gradient gives the same value.
  const std::vector<bool> fixed = FixedOutside(c, 0.5);
  std::mt19937 rng(5);
  const Path path = {c.a, testing::Perturb(Blend(c.a, c.b, 1.0 / 3), 1e-3, &rng),
                     testing::Perturb(Blend(c.a, c.b, 2.0 / 3), 1e-3, &rng), c.b};
  double expected = 0.0;
  for (int k = 1; k <= 2; ++k) {
    const Eigen::VectorXd g = 3.0 * (reference::ElasticEnergyDerivatives(c.topology, path[k - 1], path[k], c.material)
                                         .grad_deformed +
                                     reference::ElasticEnergyDerivatives(c.topology, path[k], path[k + 1], c.material)
                                         .grad_undeformed);
    for (int v = 0; v < c.topology.num_vertices; ++v)
      if (!fixed[v]) expected = std::max(expected, g.segment<3>(3 * v).cwiseAbs().maxCoeff());
  }
  EXPECT_GT(expected, 0.0);
  EXPECT_NEAR(PathEulerLagrangeResidual(c.topology, path, c.material, fixed), expected, 1e-12 * expected);
}

TEST(ModelReduction, EveryVertexFixedIsAnError) {
  const Case c = Hexagon();
  InterpolationOptions options;
  options.fixed.mask.assign(c.topology.num_vertices, true);
  EXPECT_THROW(Interpolate(c.topology, c.a, c.b, 2, c.material, options), Error);
}

}  // namespace
}  // namespace shellspace
