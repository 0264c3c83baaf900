// Discrete geodesic interpolation: Euler-Lagrange equations, optimality, symmetries,
// equidistribution, consistency in K, fixed vertices, and agreement of the solvers.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <ceres/problem.h>
#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "shellspace/interpolation.h"
#include "shellspace/path_energy.h"
#include "shellspace/procedural.h"
#include "shellspace/reference.h"
#include "shellspace/shape.h"
#include "shellspace/vertex_selection.h"
#include "test_util.h"

namespace shellspace {
namespace {

struct Scene {
  Topology topology;
  Positions a, b;
  Material material;
  double size;  // bounding-box diagonal
};

// A 9 x 9-vertex plate rolled by 3 pi / 4: large bending, little stretching.
Scene RolledPlate() {
  const TriangleMesh plate = MakePlate(8, 8);
  Scene s{Topology::FromFaces(plate.faces, plate.vertices.rows()), plate.vertices,
          RollPlate(plate.vertices, 0.75 * M_PI), Material{1.0, 1.0, 1e-2}, std::sqrt(2.0)};
  return s;
}

// A 61-vertex hexagon and a bump on it: stretching and bending.
Scene BumpedHexagon() {
  const TriangleMesh hexagon = MakeHexagon(4);
  Scene s{Topology::FromFaces(hexagon.faces, hexagon.vertices.rows()), hexagon.vertices,
          AddBump(hexagon.vertices, 0.4, 0.5), Material{1.0, 1.0, 1e-2}, 2.0};
  return s;
}

InterpolationOptions Quiet() { return InterpolationOptions(); }

double MaxVertexDistance(const Positions& p, const Positions& q) { return (p - q).rowwise().norm().maxCoeff(); }

TEST(PathEnergy, CeresProblemCostIsThePathEnergy) {
  // The problem built by AddPathEnergy: cost = E without a mask; with the boundary
  // fixed, the blocks whose vertices are all fixed are left out, and the cost differs
  // from E by exactly their (constant) energy.
  const Scene s = BumpedHexagon();
  const int K = 3;
  std::mt19937 rng(9);
  Path path = {s.a, testing::Perturb(Blend(s.a, s.b, 1.0 / 3), 0.01, &rng),
               testing::Perturb(Blend(s.a, s.b, 2.0 / 3), 0.01, &rng), s.b};
  const double energy = EvaluatePathEnergy(s.topology, path, s.material).energy;
  {
    Path memory = path;
    ceres::Problem problem;
    const PathEnergyBlocks blocks = AddPathEnergy(&problem, s.topology, &memory, s.material);
    double cost = 0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    EXPECT_NEAR(cost, energy, 1e-12 * energy);
    EXPECT_EQ(blocks.num_free_coordinates, 2 * (3 * s.topology.num_vertices - 6));
    EXPECT_EQ(problem.NumResidualBlocks(), K * (s.topology.num_faces() + static_cast<int>(s.topology.hinges.size())));
  }
  PathEnergyOptions options;
  options.fixed = VertexMask(BoundaryVertices(s.topology), s.topology.num_vertices);
  Path memory = path;
  ceres::Problem problem;
  AddPathEnergy(&problem, s.topology, &memory, s.material, options);
  double cost = 0;
  problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  int skipped_faces = 0, skipped_hinges = 0;
  auto fixed = [&](int v) { return options.fixed[v]; };
  for (int f = 0; f < s.topology.num_faces(); ++f)
    skipped_faces += fixed(s.topology.faces(f, 0)) && fixed(s.topology.faces(f, 1)) && fixed(s.topology.faces(f, 2));
  for (const Hinge& h : s.topology.hinges) skipped_hinges += fixed(h.i) && fixed(h.j) && fixed(h.k) && fixed(h.l);
  EXPECT_EQ(problem.NumResidualBlocks(),
            K * (s.topology.num_faces() - skipped_faces + static_cast<int>(s.topology.hinges.size()) - skipped_hinges));
  EXPECT_LT(cost, energy);  // the left-out blocks carry energy of their own
}

TEST(Interpolation, MidpointSatisfiesEulerLagrangeAndIsAMinimum) {
  for (const Scene& s : {RolledPlate(), BumpedHexagon()}) {
    InterpolationReport report;
    const Path path = Interpolate(s.topology, s.a, s.b, 2, s.material, Quiet(), &report);
    ASSERT_TRUE(report.converged) << report.message;
    // The hand-derived gradient of E at the returned midpoint, all coordinates
    // (gauge-pinned ones included), relative to the initial residual of the blend.
    const double el = PathEulerLagrangeResidual(s.topology, path, s.material);
    Path linear = {s.a, Blend(s.a, s.b, 0.5), s.b};
    const double el_linear = PathEulerLagrangeResidual(s.topology, linear, s.material);
    EXPECT_LT(el, 1e-9 * el_linear);
    EXPECT_EQ(el, report.el_residual);
    // Lower energy than the linear blend and than random perturbations of itself.
    const double e = EvaluatePathEnergy(s.topology, path, s.material).energy;
    EXPECT_NEAR(e, report.path_energy, 1e-12 * e);
    EXPECT_LT(e, EvaluatePathEnergy(s.topology, linear, s.material).energy);
    std::mt19937 rng(1);
    for (int trial = 0; trial < 10; ++trial) {
      Path perturbed = path;
      perturbed[1] = testing::Perturb(path[1], 1e-4 * s.size, &rng);
      EXPECT_GT(EvaluatePathEnergy(s.topology, perturbed, s.material).energy, e);
    }
  }
}

TEST(Interpolation, RigidlyMovedCopyGivesZeroEnergyAndCongruentShapes) {
  const Scene s = BumpedHexagon();
  std::mt19937 rng(4);
  const Positions moved = testing::RandomRigidMotion(s.b, &rng);
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.b, moved, 4, s.material, Quiet(), &report);
  ASSERT_TRUE(report.converged) << report.message;
  // Linear blending of a rotation shrinks the shape; the geodesic undoes that.
  EXPECT_LT(report.path_energy, 1e-16);
  for (const Positions& shape : path) EXPECT_LT(testing::AlignedDistance(shape, s.b), 1e-7 * s.size);
}

TEST(Interpolation, ReversingTheEndsReversesThePath) {
  const Scene s = BumpedHexagon();
  const int K = 4;
  InterpolationReport forward_report, backward_report;
  const Path forward = Interpolate(s.topology, s.a, s.b, K, s.material, Quiet(), &forward_report);
  const Path backward = Interpolate(s.topology, s.b, s.a, K, s.material, Quiet(), &backward_report);
  ASSERT_TRUE(forward_report.converged && backward_report.converged);
  // The energy is not symmetric (W[s, s~] != W[s~, s]), so the reversed path is not
  // the same minimizer exactly. Measured: shapes agree to 1.1e-3 of the largest vertex
  // displacement, energies to 1.05e-3; the bounds leave a factor ~3.
  for (int k = 0; k <= K; ++k) {
    EXPECT_LT(testing::AlignedDistance(forward[k], backward[K - k]), 3e-3 * MaxVertexDistance(s.a, s.b)) << k;
  }
  EXPECT_NEAR(forward_report.path_energy, backward_report.path_energy, 3e-3 * forward_report.path_energy);
}

TEST(Interpolation, DissipationIsEquidistributed) {
  const Scene s = RolledPlate();
  const int K = 8;
  InterpolationReport report;
  Interpolate(s.topology, s.a, s.b, K, s.material, Quiet(), &report);
  ASSERT_TRUE(report.converged) << report.message;
  double lowest = 1e300, highest = 0;
  for (const EnergySplit& step : report.steps) lowest = std::min(lowest, step.total), highest = std::max(highest, step.total);
  // The per-step dissipation K^2 W_k of a discrete geodesic is constant up to
  // O(1/K) terms; on this smooth roll the spread is measured at 0.84 %, and
  // E - L^2 at 1.9e-6 E.
  EXPECT_LT((highest - lowest) / highest, 0.01);
  // E >= L^2 with equality iff equidistributed.
  EXPECT_GE(report.path_energy, report.length * report.length * (1 - 1e-14));
  EXPECT_LT(report.path_energy - report.length * report.length, 1e-5 * report.path_energy);
}

TEST(Interpolation, ConsistentInK) {
  // Path energy and midpoint converge as K doubles: successive differences shrink.
  const Scene s = BumpedHexagon();
  std::vector<double> energies;
  std::vector<Positions> midpoints;
  for (int K : {2, 4, 8, 16}) {
    InterpolationReport report;
    const Path path = Interpolate(s.topology, s.a, s.b, K, s.material, Quiet(), &report);
    ASSERT_TRUE(report.converged) << K << ": " << report.message;
    energies.push_back(report.path_energy);
    midpoints.push_back(path[K / 2]);
  }
  for (int i = 1; i < static_cast<int>(energies.size()); ++i)
    std::printf("K %d: E %.12g  dE %.3e  d(midpoint) %.3e\n", 2 << i, energies[i], energies[i] - energies[i - 1],
                testing::AlignedDistance(midpoints[i], midpoints[i - 1]));
  // Measured: the energy differences shrink by 0.27 and 0.30 per doubling (second
  // order), the midpoint differences by 0.43 and 0.68 (slower, nearer first order).
  for (int i = 1; i + 1 < static_cast<int>(energies.size()); ++i) {
    EXPECT_LT(std::abs(energies[i + 1] - energies[i]), 0.4 * std::abs(energies[i] - energies[i - 1])) << i;
    EXPECT_LT(testing::AlignedDistance(midpoints[i + 1], midpoints[i]), 0.8 * testing::AlignedDistance(midpoints[i], midpoints[i - 1])) << i;
  }
}

TEST(Interpolation, FixedVerticesAreHonoredExactly) {
  const Scene s = BumpedHexagon();
  const std::vector<int> boundary = BoundaryVertices(s.topology);
  InterpolationOptions options;
  options.fixed.mask = VertexMask(boundary, s.topology.num_vertices);
  const int K = 4;
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.a, s.b, K, s.material, options, &report);
  ASSERT_TRUE(report.converged) << report.message;
  for (int k = 0; k <= K; ++k)
    for (int v : boundary) {
      const Eigen::RowVector3d expected = Blend(s.a, s.b, double(k) / K).row(v);
      EXPECT_EQ(path[k].row(v), expected) << "shape " << k << " vertex " << v;
    }
  // The free vertices satisfy the Euler-Lagrange equations.
  EXPECT_LT(PathEulerLagrangeResidual(s.topology, path, s.material, options.fixed.mask), 1e-9);
}

TEST(Interpolation, SolversAndHessianSourcesAgree) {
  // Newton (hand-derived or autodiff Hessian, Cholesky or block PCG), Ceres' trust
  // region and the paper's initialization all reach the same geodesic.
  const Scene s = RolledPlate();
  const int K = 4;
  InterpolationReport base_report;
  const Path base = Interpolate(s.topology, s.a, s.b, K, s.material, Quiet(), &base_report);
  ASSERT_TRUE(base_report.converged);
  std::vector<std::pair<std::string, InterpolationOptions>> variants;
  InterpolationOptions o;
  o.hessian = HessianSource::kAutodiff;
  variants.push_back({"autodiff Hessian", o});
  o = InterpolationOptions();
  o.linear_solver = NewtonLinearSolver::kCholesky;
  o.coarse_to_fine = false;
  variants.push_back({"cholesky, no coarse to fine", o});
  o = InterpolationOptions();
  o.initial_path = InitialPath::kPaperScheme;
  o.coarse_to_fine = false;
  variants.push_back({"paper scheme", o});
  o = InterpolationOptions();
  o.solver = InterpolationSolver::kCeresTrustRegion;
  o.relative_tolerance = 1e-8;
  variants.push_back({"ceres trust region", o});
  for (const auto& [name, options] : variants) {
    InterpolationReport report;
    const Path path = Interpolate(s.topology, s.a, s.b, K, s.material, options, &report);
    EXPECT_TRUE(report.converged) << name << ": " << report.message;
    EXPECT_NEAR(report.path_energy, base_report.path_energy, 1e-10 * base_report.path_energy) << name;
    for (int k = 1; k < K; ++k) EXPECT_LT(testing::AlignedDistance(path[k], base[k]), 1e-6 * s.size) << name << " shape " << k;
  }
}

TEST(Interpolation, ConvergesForSmallAndLargeBendingWeights) {
  // From a membrane-dominated to a bending-dominated shell (eta / edge length^2 from
  // 1.6e-7 to 1.6e2), with the automatic continuation in the bending weight. (At
  // eta = 1e2, rho = 1.6e3, the last continuation level does not converge yet.)
  for (double eta : {1e-8, 1e-4, 1.0, 10.0}) {
    Scene s = BumpedHexagon();
    s.material.bending_weight = eta;
    InterpolationReport report;
    const Path path = Interpolate(s.topology, s.a, s.b, 4, s.material, Quiet(), &report);
    EXPECT_TRUE(report.converged) << "eta " << eta << ": " << report.message;
    EXPECT_LT(report.el_residual, 1e-8 * std::max(1.0, eta)) << "eta " << eta;
    for (const Positions& shape : path) EXPECT_TRUE(shape.allFinite());
  }
}

// The faces' regression, on the third-party faces and on the shipped face alike:
// neutral -> smile, K = 4, eta = 1/3 (GOAST's beta = 1), the outer boundary loop (the
// one through `loop_vertex`, `num_fixed` vertices) fixed; converged at least as far as
// a Newton solver stopping at a gradient 2-norm of 1e-8.
void InterpolateFaces(const std::string& neutral, const std::string& smile, int loop_vertex, int num_fixed,
                      Topology* topology, InterpolationOptions* options, Path* path, InterpolationReport* report) {
  const Shape shape = LoadShape(neutral);
  const Positions b = LoadCompatiblePositions(smile, shape.topology);
  *topology = shape.topology;
  options->fixed.mask = VertexMask(BoundaryVertices(shape.topology, loop_vertex), shape.topology.num_vertices);
  ASSERT_EQ(std::count(options->fixed.mask.begin(), options->fixed.mask.end(), true), num_fixed);
  *path = Interpolate(shape.topology, shape.positions, b, 4, Material{1.0, 1.0, 1.0 / 3.0}, *options, report);
  ASSERT_TRUE(report->converged) << report->message;
  EXPECT_LT(report->el_residual, 1e-8);
}

TEST(Interpolation, FacesMatchTheReferenceImplementation) {
  // The faces benchmark scene. A reference implementation (hand-derived Newton)
  // reaches a path energy of 1518.4957.
  const std::string neutral = testing::SharedDataPath("faces/neutral.ply");
  const std::string smile = testing::SharedDataPath("faces/smile.ply");
  if (neutral.empty() || smile.empty()) GTEST_SKIP() << "../shared/data/faces absent: skipping the face meshes";
  Topology topology;
  InterpolationOptions options;
  Path path;
  InterpolationReport report;
  InterpolateFaces(neutral, smile, 6137, 145, &topology, &options, &path, &report);
  if (HasFatalFailure()) return;
  EXPECT_NEAR(report.path_energy, 1518.4957, 5e-5);
}

TEST(Interpolation, ShippedFaceMatchesReferenceValues) {
  // The faces' regression on the project's own face (data/face.obj, face_smile.obj),
  // which a clean clone has. The recorded path energy is what
  //   build/shellspace interpolate data/face.obj data/face_smile.obj -K 4 \
  //     --bending-weight 0.33333333333333331 --fixed-boundary --json
  // prints (17 significant digits). At a minimum the energy is second order in the
  // path's error, so every solver and Hessian source agrees on it to 1e-10 relative
  // (SolversAndHessianSourcesAgree): the tolerance here.
  Topology topology;
  InterpolationOptions options;
  Path path;
  InterpolationReport report;
  InterpolateFaces(testing::DataPath("face.obj"), testing::DataPath("face_smile.obj"), 0, 72, &topology, &options,
                   &path, &report);
  if (HasFatalFailure()) return;
  EXPECT_NEAR(report.path_energy, 64.4878625169423, 1e-10 * 64.4878625169423);
  // Independent of the solver's bookkeeping: K sum_k W[s_{k-1}, s_k] of the returned
  // path from the hand-derived reference, and lower than the linear blend's.
  const Material material{1.0, 1.0, 1.0 / 3.0};
  const int K = 4;
  double energy = 0.0;
  for (int k = 1; k <= K; ++k)
    energy += K * reference::ElasticEnergyDerivatives(topology, path[k - 1], path[k], material,
                                                      {true, true, false, false}).total;
  EXPECT_NEAR(energy, report.path_energy, 1e-12 * energy);
  Path linear = path;
  for (int k = 1; k < K; ++k) linear[k] = Blend(path[0], path[K], double(k) / K);
  const double linear_energy = EvaluatePathEnergy(topology, linear, material).energy;
  EXPECT_LT(report.path_energy, linear_energy);
  // Stationary: central differences of E (the functors) along random moves of the free
  // vertices of the inner shapes vanish, against their size at the linear blend; and
  // such moves raise E.
  std::mt19937 rng(23);
  for (int trial = 0; trial < 4; ++trial) {
    std::vector<Positions> direction(K + 1, Positions::Zero(topology.num_vertices, 3));
    for (int k = 1; k < K; ++k) {
      direction[k] = testing::Perturb(direction[k], 1.0, &rng);
      for (int v = 0; v < topology.num_vertices; ++v)
        if (options.fixed.mask[v]) direction[k].row(v).setZero();
    }
    auto energy_along = [&](const Path& base, double t) {
      Path moved = base;
      for (int k = 1; k < K; ++k) moved[k] += t * direction[k];
      return EvaluatePathEnergy(topology, moved, material).energy;
    };
    // Central differences at h and h / 2, extrapolated (Richardson): error O(h^4).
    auto slope_at = [&](const Path& base) {
      const double h = 1e-3;
      auto central = [&](double step) { return (energy_along(base, step) - energy_along(base, -step)) / (2 * step); };
      return (4 * central(h / 2) - central(h)) / 3;
    };
    const double slope = slope_at(path), linear_slope = slope_at(linear);
    EXPECT_LT(std::abs(slope), 1e-7 * std::abs(linear_slope)) << "trial " << trial;
    EXPECT_GT(energy_along(path, 1e-3), report.path_energy) << "trial " << trial;
    EXPECT_GT(energy_along(path, -1e-3), report.path_energy) << "trial " << trial;
  }
}

TEST(Interpolation, OneStepAndBadInput) {
  const Scene s = BumpedHexagon();
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.a, s.b, 1, s.material, Quiet(), &report);
  ASSERT_EQ(path.size(), 2u);
  EXPECT_NEAR(report.path_energy, ElasticEnergy(s.topology, s.a, s.b, s.material).total, 1e-14);
  EXPECT_THROW(Interpolate(s.topology, s.a, s.b, 0, s.material), Error);
  EXPECT_THROW(Interpolate(s.topology, s.a, s.b.topRows(10), 2, s.material), Error);
  Positions nan = s.b;
  nan(3, 1) = std::nan("");
  EXPECT_THROW(Interpolate(s.topology, s.a, nan, 2, s.material), Error);
  InterpolationOptions wrong_mask;
  wrong_mask.fixed.mask.assign(5, true);
  EXPECT_THROW(Interpolate(s.topology, s.a, s.b, 2, s.material, wrong_mask), Error);
  // Interpolation's fixed vertices move linearly only.
  InterpolationOptions held;
  held.fixed.motion = FixedMotion::kHold;
  EXPECT_THROW(Interpolate(s.topology, s.a, s.b, 2, s.material, held), Error);
}

TEST(Interpolation, TimeLimitStopsEverySolveAndSaysSo) {
  const Scene s = RolledPlate();
  InterpolationReport free_report, generous_report, spent_report;
  const Path free = Interpolate(s.topology, s.a, s.b, 4, s.material, Quiet(), &free_report);
  ASSERT_TRUE(free_report.converged) << free_report.message;
  ASSERT_GT(free_report.coarse_iterations, 0);  // coarse to fine: K = 2 and midpoints first
  // A limit the solve stays within changes nothing, bit for bit.
  InterpolationOptions generous;
  generous.time_limit_seconds = 1e6;
  const Path same = Interpolate(s.topology, s.a, s.b, 4, s.material, generous, &generous_report);
  EXPECT_TRUE(generous_report.converged);
  EXPECT_EQ(generous_report.iterations, free_report.iterations);
  for (int k = 0; k <= 4; ++k) EXPECT_EQ(MaxVertexDistance(same[k], free[k]), 0.0) << k;
  // A spent limit stops the coarse solve, the midpoints and the last solve before
  // their first step: nothing converged, and the report says why.
  InterpolationOptions spent;
  spent.time_limit_seconds = 1e-9;
  const Path stopped = Interpolate(s.topology, s.a, s.b, 4, s.material, spent, &spent_report);
  EXPECT_FALSE(spent_report.converged);
  EXPECT_EQ(spent_report.termination, Termination::kTimeLimit);
  EXPECT_EQ(spent_report.iterations, 0);
  EXPECT_EQ(spent_report.coarse_iterations, 0);
  EXPECT_NE(spent_report.message.find("time limit"), std::string::npos) << spent_report.message;
  ASSERT_EQ(stopped.size(), 5u);
  EXPECT_EQ(MaxVertexDistance(stopped.front(), s.a), 0.0);
  EXPECT_EQ(MaxVertexDistance(stopped.back(), s.b), 0.0);
  EXPECT_GT(spent_report.el_residual, free_report.el_residual);
  // Ceres stops on it too.
  spent.solver = InterpolationSolver::kCeresTrustRegion;
  spent.coarse_to_fine = false;
  Interpolate(s.topology, s.a, s.b, 2, s.material, spent, &spent_report);
  EXPECT_FALSE(spent_report.converged);
  EXPECT_EQ(spent_report.termination, Termination::kTimeLimit) << spent_report.message;
  for (const double bad : {-1.0, std::nan(""), std::numeric_limits<double>::infinity()}) {
    InterpolationOptions wrong;
    wrong.time_limit_seconds = bad;
    EXPECT_THROW(Interpolate(s.topology, s.a, s.b, 2, s.material, wrong), Error) << bad;
  }
}

}  // namespace
}  // namespace shellspace
