// The Newton structure kept between path solves (src/solvers/path_newton.h PathNewtonCache,
// src/calculus/interpolation_cache.h): what is reused and when it is rebuilt, and that solves
// through the cache return exactly what fresh solves return; the block factors' symbolic
// analyses (src/solvers/newton_system.h), shared by the blocks of one pattern.
#include "calculus/interpolation_cache.h"
#include "linalg/cholmod_views.h"
#include "linalg/serial_threads.h"
#include "linalg/supernodal_cholesky.h"
#include "solvers/newton_system.h"
#include "solvers/path_newton.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "shellspace/gauge.h"
#include "shellspace/interpolation.h"
#include "shellspace/path_energy.h"
#include "shellspace/procedural.h"
#include "shellspace/transport.h"
#include "shellspace/vertex_selection.h"

namespace shellspace {
namespace {

double MaxDifference(const Path& p, const Path& q) {
  double d = 0.0;
  for (std::size_t k = 0; k < p.size(); ++k) d = std::max(d, (p[k] - q[k]).cwiseAbs().maxCoeff());
  return d;
}

struct Plate {
  Topology topology;
  Positions flat;
};

Plate MakeTestPlate() {
  const TriangleMesh plate = MakePlate(8, 8);
  return {Topology::FromFaces(plate.faces, plate.vertices.rows()), plate.vertices};
}

std::vector<VertexDofs> InnerDofs(const Topology& topology, const Path& path, const std::vector<bool>& fixed) {
  std::vector<VertexDofs> dofs;
  for (std::size_t k = 1; k + 1 < path.size(); ++k) dofs.push_back(ChooseVertexDofs(topology, path[k], fixed));
  return dofs;
}

TEST(PathNewtonCache, ReusesTheProblemForTheSameStructureAndRebuildsOtherwise) {
  const Plate s = MakeTestPlate();
  const Material material{1.0, 1.0, 1e-2};
  const Path path = {s.flat, RollPlate(s.flat, 0.3), RollPlate(s.flat, 0.6)};
  internal::PathNewtonCache cache;
  auto problem = [&](const Material& m, const Path& p, const std::vector<bool>& fixed) {
    return &cache.Problem(s.topology, m, internal::ShapeGraph::Chain(static_cast<int>(p.size()) - 1), InnerDofs(s.topology, p, fixed), fixed,
                          HessianSource::kHandDerived, 2, true);
  };
  const internal::PathNewtonProblem* first = problem(material, path, {});
  const internal::NewtonSolverState* state = cache.solver_state();
  // Other shapes (another gauge basis, the same DOF counts): reused.
  const Path other = {s.flat, RollPlate(s.flat, 0.5), BendPlate(s.flat, 0.4)};
  EXPECT_EQ(problem(material, other, {}), first);
  EXPECT_EQ(cache.solver_state(), state);
  // Another bending weight, K or mask: rebuilt, with a fresh solver state.
  Material stiffer = material;
  stiffer.bending_weight *= 10;
  const internal::PathNewtonProblem* rebuilt = problem(stiffer, path, {});
  EXPECT_TRUE(rebuilt->Matches(s.topology, stiffer, internal::ShapeGraph::Chain(2), InnerDofs(s.topology, path, {}), {},
                               HessianSource::kHandDerived, 2, true));
  EXPECT_FALSE(rebuilt->Matches(s.topology, material, internal::ShapeGraph::Chain(2), InnerDofs(s.topology, path, {}), {},
                                HessianSource::kHandDerived, 2, true));
  EXPECT_NE(cache.solver_state(), state);
  // (Each call may free the problem the previous one returned.)
  EXPECT_EQ(problem(material, {s.flat, path[1], path[1], path[2]}, {})->num_blocks(), 2);
  const int free_unknowns = problem(material, path, {})->num_unknowns();
  EXPECT_EQ(free_unknowns, 3 * 81 - 6);  // one inner shape, the gauge removed
  const std::vector<bool> fixed = VertexMask(BoundaryVertices(s.topology), s.topology.num_vertices);
  EXPECT_EQ(problem(material, path, fixed)->num_unknowns(), 3 * 49);  // the 32 boundary vertices fixed
}

// A sequence of solves through one cache, as a Schild's ladder makes: free plates (the
// gauge's bases change between the solves), then with the boundary fixed, then a K
// that evicts the kept structure, then the first K again.
TEST(PathNewtonCache, SolvesEqualFreshSolvesExactly) {
  const Plate s = MakeTestPlate();
  const Material material{1.0, 1.0, 1e-2};
  const std::vector<bool> boundary = VertexMask(BoundaryVertices(s.topology), s.topology.num_vertices);
  struct Solve {
    Positions b;
    int num_steps;
    std::vector<bool> fixed;
  };
  const std::vector<Solve> solves = {
      {RollPlate(s.flat, 0.8), 4, {}},       {BendPlate(s.flat, 0.7, 0.3), 4, {}}, {RollPlate(s.flat, 0.5), 4, {}},
      {BendPlate(s.flat, 0.6), 4, boundary}, {BendPlate(s.flat, 0.9), 4, boundary}, {RollPlate(s.flat, 0.8), 2, {}},
      {BendPlate(s.flat, 0.5, 0.5), 4, {}},
  };
  internal::PathNewtonCache cache;
  for (std::size_t i = 0; i < solves.size(); ++i) {
    SCOPED_TRACE("solve " + std::to_string(i));
    InterpolationOptions options;
    options.fixed.mask = solves[i].fixed;
    options.coarse_to_fine = false;
    InterpolationReport fresh_report, cached_report;
    const Path fresh = Interpolate(s.topology, s.flat, solves[i].b, solves[i].num_steps, material, options,
                                   &fresh_report);
    const Path cached = internal::Interpolate(s.topology, s.flat, solves[i].b, solves[i].num_steps, material,
                                              options, &cached_report, &cache);
    ASSERT_TRUE(fresh_report.converged) << fresh_report.message;
    EXPECT_GT(fresh_report.iterations, 1);
    EXPECT_EQ(cached_report.iterations, fresh_report.iterations);
    EXPECT_EQ(cached_report.el_residual, fresh_report.el_residual);
    EXPECT_EQ(MaxDifference(cached, fresh), 0.0);
  }
}


// Warm-started solves, as a ladder's rungs make: the geodesic to a nearby end shape,
// started from the previous geodesic moved onto the new ends. Where Newton takes a
// chord step (CG on the previous iterate's Hessian) it still ends within the
// tolerance (1e-9 here; the chord steps go from ~2e-9 to ~2e-11), at the geodesic a
// cold solve to a tight tolerance finds.
TEST(PathNewton, ChordStepsOfWarmStartsMeetTheTolerance) {
  const Plate s = MakeTestPlate();
  const Material material{1.0, 1.0, 1e-2};
  const int num_steps = 4;
  int chord_iterations = 0;
  InterpolationOptions tight;
  tight.coarse_to_fine = false;
  tight.relative_tolerance = 1e-13;
  Path previous = Interpolate(s.topology, s.flat, RollPlate(s.flat, 1.0), num_steps, material, tight);
  for (double angle : {1.01, 1.02, 1.04, 1.07}) {
    SCOPED_TRACE("angle " + std::to_string(angle));
    const Positions b = RollPlate(s.flat, angle);
    Path path = previous;
    for (int k = 0; k <= num_steps; ++k) path[k] += double(k) / num_steps * (b - previous.back());
    std::vector<VertexDofs> dofs = InnerDofs(s.topology, path, {});
    internal::PathNewtonProblem problem(s.topology, material, internal::ShapeGraph::Chain(num_steps), std::move(dofs), {},
                                        HessianSource::kHandDerived, 2);
    problem.SetDroppedEnergy(path);
    internal::NewtonOptions newton;
    newton.tolerance = 1e-9;
    const internal::NewtonReport report = internal::MinimizePathEnergyNewton(problem, &path, newton);
    ASSERT_TRUE(report.converged) << report.message;
    EXPECT_LE(report.el_residual, newton.tolerance);
    EXPECT_LE(PathEulerLagrangeResidual(s.topology, path, material), newton.tolerance);
    chord_iterations += report.chord_iterations;
    const Path reference = Interpolate(s.topology, s.flat, b, num_steps, material, tight);
    // Each inner shape is determined up to a rigid motion (the gauge vertices differ
    // with the starting paths): compared rigidly aligned.
    double difference = 0.0;
    for (int k = 1; k < num_steps; ++k)
      difference = std::max(difference, (RigidlyAligned(path[k], reference[k]) - reference[k]).cwiseAbs().maxCoeff());
    EXPECT_LT(difference, 1e-10);  // the solves agree to ~1e-12 (plate of size 1)
    previous = path;
  }
  EXPECT_GE(chord_iterations, 1);  // the case this test is about occurred
}

// NewtonSystem's block factors: the blocks of one pattern share one symbolic analysis,
// a block of another pattern (other gauge vertices, as a differently shaped inner
// shape chooses; the same number of unknowns) gets its own, and every block's solve is
// that of an analysis of its own block. (To rounding: the concurrent factorizations
// and solves round differently between runs in their last bits, with or without
// shared analyses; the factors of a copied analysis are compared bit for bit in
// test_supernodal_solve.cc.)
TEST(NewtonSystem, BlocksOfOnePatternShareOneAnalysisAndSolveAsTheirOwn) {
  const internal::SerialBlas serial_blas{internal::SerialBlas::Always()};
  const Plate s = MakeTestPlate();
  const Material material{1.0, 1.0, 1e-2};
  InterpolationOptions options;
  options.coarse_to_fine = false;
  const Path path = Interpolate(s.topology, s.flat, RollPlate(s.flat, 0.8), 4, material, options);
  const VertexDofs flat = ChooseVertexDofs(s.topology, s.flat, {});
  const VertexDofs other = ChooseVertexDofs(s.topology, path[2], {});
  ASSERT_EQ(other.num_dofs, flat.num_dofs);
  ASSERT_NE(other.dims, flat.dims);  // the case of a pattern of its own
  for (const bool mixed : {false, true}) {
    SCOPED_TRACE(mixed ? "the middle block of another pattern" : "one pattern");
    internal::PathNewtonProblem problem(s.topology, material, internal::ShapeGraph::Chain(4),
                                        {flat, mixed ? other : flat, flat}, {}, HessianSource::kHandDerived, 2);
    Eigen::VectorXd gradient;
    double el_residual = 0.0;
    Eigen::SparseMatrix<double> hessian;
    problem.Evaluate(path, &gradient, &el_residual, &hessian);
    internal::NewtonSystem system(problem, NewtonLinearSolver::kBlockPcg, internal::CholeskyOrdering::kMetis);
    double shift = -1.0;
    ASSERT_TRUE(system.Factorize(hessian, false, &shift));  // positive definite at the geodesic
    EXPECT_EQ(system.symbolic_analyses(), mixed ? 2 : 1);
    const Eigen::VectorXd solved = system.SolveWithBlockFactors(gradient);
    for (int b = 0; b < problem.num_blocks(); ++b) {
      const int begin = problem.block_offset(b), size = problem.block_offset(b + 1) - begin;
      const Eigen::SparseMatrix<double> block = hessian.block(begin, begin, size, size);
      const cholmod_sparse view = internal::SymmetricView(block, internal::StoredTriangle::kUpper);
      internal::SupernodalCholesky own({internal::CholeskyOrdering::kMetis, true, false, problem.num_threads()});
      ASSERT_TRUE(own.Analyze(view));
      ASSERT_TRUE(own.Factorize(view));
      Eigen::VectorXd x = gradient.segment(begin, size);
      own.Forward(x.data());
      own.Backward(x.data());
      EXPECT_LE((x - solved.segment(begin, size)).norm(), 1e-12 * x.norm()) << "block " << b;
    }
    // Later factorizations keep the analyses (and free the third block's values until
    // its turn): the same factors.
    ASSERT_TRUE(system.Factorize(hessian, true, &shift));
    EXPECT_EQ(shift, 0.0);
    EXPECT_EQ(system.symbolic_analyses(), mixed ? 2 : 1);
    EXPECT_LE((system.SolveWithBlockFactors(gradient) - solved).norm(), 1e-12 * solved.norm());
  }
}

}  // namespace
}  // namespace shellspace
