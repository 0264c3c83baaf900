// Geodesic extrapolation: F and its autodiff Jacobian against the hand-derived
// reference, F's orthogonality to the rigid motions of s_k, the gauge, quadratic
// convergence of both solvers and their agreement, rigid motions, equidistributed
// dissipation, fixed vertices, the membrane barrier, and consistency with
// interpolation (shooting reproduces a discrete geodesic; Exp after Log).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "shellspace/metric.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/extrapolation.h"
#include "shellspace/gauge.h"
#include "shellspace/interpolation.h"
#include "shellspace/names.h"
#include "shellspace/path_energy.h"
#include "shellspace/procedural.h"
#include "shellspace/reference.h"
#include "shellspace/shape.h"
#include "shellspace/vertex_selection.h"
#include "test_util.h"

namespace shellspace {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

double Diagonal(const Positions& shape) { return (shape.colwise().maxCoeff() - shape.colwise().minCoeff()).norm(); }

double MaxDistance(const Positions& a, const Positions& b) { return (a - b).rowwise().norm().maxCoeff(); }

double MaxRelativeError(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), 1e-300);
}

// The 6 rigid-motion fields at `shape` (translations, rotations about the origin),
// as columns of a 3m x 6 matrix.
MatrixXd RigidFields(const Positions& shape) {
  MatrixXd fields = MatrixXd::Zero(3 * shape.rows(), 6);
  for (Eigen::Index v = 0; v < shape.rows(); ++v) {
    const Eigen::Vector3d x = shape.row(v).transpose();
    fields.block<3, 3>(3 * v, 0).setIdentity();
    for (int axis = 0; axis < 3; ++axis) fields.block<3, 1>(3 * v, 3 + axis) = Eigen::Vector3d::Unit(axis).cross(x);
  }
  return fields;
}

// The DOF basis of gauge.h as a 3m x num_dofs matrix.
MatrixXd DofBasis(const VertexDofs& dofs) {
  MatrixXd basis = MatrixXd::Zero(3 * dofs.dims.size(), dofs.num_dofs);
  for (std::size_t v = 0; v < dofs.dims.size(); ++v)
    basis.block(3 * v, dofs.offset[v], 3, dofs.dims[v]) = dofs.basis[v].leftCols(dofs.dims[v]);
  return basis;
}

// The shipped hexagon (331 vertices, circumradius 1) and its bump.
struct Hexagon {
  Shape flat = LoadShape(testing::DataPath("hexagon.obj"));
  Positions bump = LoadCompatiblePositions(testing::DataPath("hexagon_bump.obj"), flat.topology);
  const Topology& topology() const { return flat.topology; }
  const Positions& s0() const { return flat.positions; }
  // The linear blend a fraction t of the way from the flat hexagon to the bump.
  Positions Toward(double t) const { return flat.positions + t * (bump - flat.positions); }
};

// A small random triple (s_{k-1}, s_k, s_{k+1}) on a perturbed mesh: nothing special
// (no flat hinge, no right angle).
struct Triple {
  std::string name;
  Topology topology;
  Positions previous, current, next;
};

std::vector<Triple> SmallTriples() {
  std::mt19937 rng(11);
  std::vector<Triple> triples;
  const TriangleMesh plate = MakePlate(4, 3);
  const Positions p = testing::Perturb(plate.vertices, 0.05, &rng);
  triples.push_back({"plate", Topology::FromFaces(plate.faces, plate.vertices.rows()), p,
                     testing::Perturb(BendPlate(p, 0.5, 0.2), 0.03, &rng),
                     testing::Perturb(BendPlate(p, 1.0, 0.4), 0.03, &rng)});
  const TriangleMesh sphere = MakeSphere(1);
  const Positions q = testing::Perturb(sphere.vertices, 0.05, &rng);
  Positions squashed = q;
  squashed.col(2) *= 0.8;
  triples.push_back({"sphere", Topology::FromFaces(sphere.faces, sphere.vertices.rows()), q,
                     testing::Perturb(squashed, 0.03, &rng),
                     testing::RandomRigidMotion(testing::Perturb(squashed, 0.05, &rng), &rng)});
  const TriangleMesh cylinder = MakeCylinder(6, 3);
  const Positions c = testing::Perturb(cylinder.vertices, 0.02, &rng);
  triples.push_back({"cylinder", Topology::FromFaces(cylinder.faces, cylinder.vertices.rows()), c,
                     testing::Perturb(TwistCylinder(c, 0.4), 0.02, &rng),
                     testing::Perturb(TwistCylinder(c, 0.9), 0.02, &rng)});
  return triples;
}

const Material kMaterial{1.3, 0.7, 0.05};

// F = d2 W[s_{k-1}, s_k] + d1 W[s_k, s_{k+1}] from the functors' Jets and its Jacobian
// dF/ds_{k+1}, from the functors' nested Jets and from the hand-derived element
// Hessians, agree with the hand-derived gradients and the hand-derived mixed Hessian
// hess_mixed of W[s_k, s_{k+1}] (rows s_k, columns s_{k+1}), not its transpose.
// Agreement is at rounding level (observed ~1e-15 relative).
TEST(Extrapolation, ResidualAndJacobianMatchHandDerived) {
  for (const Triple& t : SmallTriples())
    for (const HessianSource source : {HessianSource::kAutodiff, HessianSource::kHandDerived}) {
      SCOPED_TRACE(t.name + (source == HessianSource::kAutodiff ? ", nested Jets" : ", hand-derived"));
      const ExtrapolationSystem system =
          EvaluateExtrapolationSystem(t.topology, t.previous, t.current, t.next, kMaterial, true, source);
      const reference::Derivatives first =
          reference::ElasticEnergyDerivatives(t.topology, t.previous, t.current, kMaterial);
      const reference::Derivatives second =
          reference::ElasticEnergyDerivatives(t.topology, t.current, t.next, kMaterial);
      const VectorXd expected = first.grad_deformed + second.grad_undeformed;
      EXPECT_LT(MaxRelativeError(system.residual, expected), 1e-12);
      const MatrixXd jacobian(system.jacobian), mixed(second.hess_mixed);
      EXPECT_LT(MaxRelativeError(jacobian, mixed), 1e-12);
      EXPECT_GT(MaxRelativeError(jacobian, mixed.transpose()), 1e-2) << "the Jacobian is not symmetric here";
      // The values-only evaluation gives the same F.
      EXPECT_LT(MaxRelativeError(EvaluateExtrapolationSystem(t.topology, t.previous, t.current, t.next, kMaterial, false)
                                     .residual,
                                 system.residual),
                1e-14);
    }
}

// F is orthogonal to the rigid motions at s_k (W[s, .] is invariant under rigid
// motions of s, and d1 W is the derivative in s) for every s_{k+1}, and its Jacobian's
// left null space holds them; the rotations at s_{k+1} are not orthogonal to F.
TEST(Extrapolation, ResidualIsOrthogonalToRigidMotionsOfCurrentShape) {
  for (const Triple& t : SmallTriples()) {
    SCOPED_TRACE(t.name);
    const ExtrapolationSystem system =
        EvaluateExtrapolationSystem(t.topology, t.previous, t.current, t.next, kMaterial);
    const MatrixXd at_current = RigidFields(t.current), at_next = RigidFields(t.next);
    const double scale = system.residual.norm() * at_current.colwise().norm().maxCoeff();
    EXPECT_LT((at_current.transpose() * system.residual).cwiseAbs().maxCoeff(), 1e-13 * scale);
    const MatrixXd left = at_current.transpose() * MatrixXd(system.jacobian);
    EXPECT_LT(left.cwiseAbs().maxCoeff(), 1e-13 * MatrixXd(system.jacobian).norm() * at_current.norm());
    // Translations are the same fields at both shapes; rotations are not.
    EXPECT_GT((at_next.rightCols<3>().transpose() * system.residual).cwiseAbs().maxCoeff(), 1e-3 * scale);
  }
}

// The Jacobian's kernel is exactly the 6 rigid motions of s_{k+1} (paper, Theorem 2,
// near the rest state); the gauge of gauge.h removes them: P^T M P is non-singular
// with a smallest singular value of the order of M's 7th smallest.
TEST(Extrapolation, GaugeRemovesExactlyTheRigidMotions) {
  const Triple t = SmallTriples()[0];
  const Positions next = 2 * t.current - t.previous;
  const ExtrapolationSystem system = EvaluateExtrapolationSystem(t.topology, t.previous, t.current, next, kMaterial);
  const MatrixXd m(system.jacobian);
  const VectorXd sigma = Eigen::JacobiSVD<MatrixXd>(m).singularValues();
  const int n = static_cast<int>(sigma.size());
  EXPECT_LT(sigma[n - 6], 1e-12 * sigma[0]);  // 6 zero singular values
  EXPECT_GT(sigma[n - 7], 1e-4 * sigma[0]);
  EXPECT_LT((m * RigidFields(next)).cwiseAbs().maxCoeff(), 1e-12 * sigma[0] * RigidFields(next).norm());
  const MatrixXd p = DofBasis(ChooseVertexDofs(t.topology, next, {}));
  ASSERT_EQ(p.cols(), n - 6);
  const VectorXd reduced = Eigen::JacobiSVD<MatrixXd>(p.transpose() * m * p).singularValues();
  EXPECT_GT(reduced[reduced.size() - 1], 0.05 * sigma[n - 7]);
}

// Newton converges quadratically on a smooth example: r_{i+1} <= C r_i^2 with a
// moderate C for every iteration above the rounding floor, in a handful of
// iterations, for both solvers (Gauss-Newton is Newton since F vanishes at the root).
TEST(Extrapolation, ConvergesQuadratically) {
  const Hexagon hex;
  for (const ExtrapolationSolver solver : {ExtrapolationSolver::kNewtonLU, ExtrapolationSolver::kCeresLeastSquares}) {
    ExtrapolationOptions options;
    options.solver = solver;
    options.relative_tolerance = 1e-15;  // iterate down to the rounding floor
    options.absolute_tolerance = 0.0;
    ExtrapolationReport report;
    ExtrapolateStep(hex.topology(), hex.s0(), hex.Toward(0.1), Material(), options, &report);
    std::string history;
    for (double r : report.residual_history) history += " " + std::to_string(r);
    SCOPED_TRACE("residual history:" + history);
    EXPECT_TRUE(report.converged) << report.message;
    EXPECT_LE(report.iterations, 5);
    const std::vector<double>& r = report.residual_history;
    ASSERT_GE(r.size(), 4u);
    // Observed: 7.5e-4, 3.7e-6, 9.1e-12, 6e-16; r_{i+1} / r_i^2 = 6.5, 0.68.
    int quadratic_steps = 0;
    for (std::size_t i = 0; i + 1 < r.size(); ++i) {
      if (r[i + 1] < 100 * report.rounding_floor) break;
      EXPECT_LE(r[i + 1], 20.0 * r[i] * r[i]) << "iteration " << i + 1;
      ++quadratic_steps;
    }
    EXPECT_GE(quadratic_steps, 2);
    EXPECT_LE(report.residual, 1e-14);
  }
}

// All solvers reach the same root (same gauge), with and without fixed vertices:
// Newton (one LU per iteration), Newton keeping its factorization (chord steps, fewer
// factorizations), the default quasi-Newton (one Cholesky of the metric at s_k) and
// Ceres. Observed differences ~1e-15 of the diagonal (all at the rounding floor).
// Tolerance 1e-14 relative (solvers stop at their rounding floors), the hexagon's
// boundary fixed or not.
ExtrapolationOptions TightOptions(const Hexagon& hex, bool fix_boundary) {
  ExtrapolationOptions options;
  options.relative_tolerance = 1e-14;
  if (fix_boundary) options.fixed.mask = VertexMask(BoundaryVertices(hex.topology()), hex.topology().num_vertices);
  return options;
}

TEST(Extrapolation, SolversAgree) {
  const Hexagon hex;
  for (const bool fix_boundary : {false, true}) {
    SCOPED_TRACE(fix_boundary ? "boundary fixed" : "free");
    ExtrapolationOptions options = TightOptions(hex, fix_boundary);
    auto solve = [&](ExtrapolationSolver solver, bool reuse, ExtrapolationReport* report) {
      options.solver = solver;
      options.reuse_factorization = reuse;
      const Positions s2 = ExtrapolateStep(hex.topology(), hex.s0(), hex.Toward(0.15), Material(), options, report);
      EXPECT_TRUE(report->converged) << report->message;
      return s2;
    };
    ExtrapolationReport lu_report, reuse_report, quasi_report, ceres_report;
    const Positions lu = solve(ExtrapolationSolver::kNewtonLU, false, &lu_report);
    const Positions reuse = solve(ExtrapolationSolver::kNewtonLU, true, &reuse_report);
    const Positions quasi = solve(ExtrapolationSolver::kQuasiNewton, false, &quasi_report);
    const Positions ceres = solve(ExtrapolationSolver::kCeresLeastSquares, false, &ceres_report);
    EXPECT_LT(MaxDistance(lu, ceres), 1e-12 * Diagonal(lu));
    EXPECT_LT(MaxDistance(lu, reuse), 1e-12 * Diagonal(lu));
    EXPECT_LT(MaxDistance(lu, quasi), 1e-12 * Diagonal(lu));
    EXPECT_EQ(lu_report.factorizations, lu_report.iterations);
    EXPECT_LT(reuse_report.factorizations, lu_report.factorizations);
    // The quasi-Newton solve needs its one Cholesky and no Newton fallback.
    EXPECT_EQ(quasi_report.factorizations, 1);
    EXPECT_TRUE(quasi_report.fallback.empty()) << quasi_report.fallback;
    EXPECT_LE(quasi_report.iterations, 15);
  }
}

// A step too large for the quasi-Newton chord iteration: the shipped cylinder, s_1 = s_0
// + 0.3 (twisted - s_0), eta = 1e-3; the shot's third step leaves the chord
// iteration's reach (it stalls), and Newton-Krylov, preconditioned by the same
// Cholesky, finishes it: no further factorization (the LU would need one per
// iteration), the same root as Newton-LU's.
TEST(Extrapolation, LargeStepStaysOnTheCholesky) {
  const Shape cylinder = LoadShape(testing::DataPath("cylinder.obj"));
  const Positions twisted = LoadCompatiblePositions(testing::DataPath("cylinder_twisted.obj"), cylinder.topology);
  const Positions& s0 = cylinder.positions;
  const Positions s1 = s0 + 0.3 * (twisted - s0);
  const Material material{1.0, 1.0, 1e-3};
  ExtrapolationOptions options;
  ShootingReport quasi_report, lu_report;
  const Path quasi = Shoot(cylinder.topology, s0, s1, 3, material, options, &quasi_report);
  options.solver = ExtrapolationSolver::kNewtonLU;
  const Path lu = Shoot(cylinder.topology, s0, s1, 3, material, options, &lu_report);
  ASSERT_TRUE(quasi_report.converged) << quasi_report.message;
  ASSERT_TRUE(lu_report.converged) << lu_report.message;
  int krylov_steps = 0;
  for (const ShootingStep& step : quasi_report.steps) {
    EXPECT_EQ(step.solve.factorizations, 1) << "s_" << step.shape << ": " << step.solve.fallback;
    if (step.solve.krylov_iterations > 0) ++krylov_steps;
  }
  EXPECT_GE(krylov_steps, 1);
  EXPECT_FALSE(quasi_report.steps.back().solve.fallback.empty());
  EXPECT_LT(MaxDistance(quasi.back(), lu.back()), 1e-10 * Diagonal(lu.back()));
}

// An Extrapolator keeps the structure, ordering and analysis over its steps: each of
// its steps equals ExtrapolateStep from the same pair (same solver, another ordering),
// also where the steps' DOF patterns differ (free mesh: the gauge vertices move).
TEST(Extrapolation, ExtrapolatorStepsEqualSingleSteps) {
  const Hexagon hex;
  for (const bool fix_boundary : {false, true}) {
    SCOPED_TRACE(fix_boundary ? "boundary fixed" : "free");
    const ExtrapolationOptions options = TightOptions(hex, fix_boundary);
    Extrapolator extrapolator(hex.topology(), Material(), options);
    Path path = {hex.s0(), hex.Toward(0.1)};
    for (int step = 0; step < 3; ++step) {
      ExtrapolationReport kept, single;
      const Positions next = extrapolator.Step(path[step], path[step + 1], &kept);
      const Positions alone = ExtrapolateStep(hex.topology(), path[step], path[step + 1], Material(), options, &single);
      EXPECT_TRUE(kept.converged) << kept.message;
      EXPECT_TRUE(single.converged) << single.message;
      EXPECT_LT(MaxDistance(next, alone), 1e-12 * Diagonal(alone)) << "step " << step;
      path.push_back(next);
    }
  }
  EXPECT_THROW(Extrapolator(Hexagon().topology(), Material{1.0, 1.0, -1.0}), Error);
}

// The metric G = Hess_2 W[s, .] at s from the functors' residual Jacobians (J^T J)
// equals minus the extrapolation Jacobian at s_{k+1} = s_k from nested Jets, and the
// hand-derived Hessian of the deformed argument at the rest state; it is symmetric,
// positive semi-definite, and annihilates the rigid motions. Observed agreement
// ~1e-15 relative.
TEST(Extrapolation, MetricIsTheRestHessian) {
  const Hexagon hex;
  const Positions s = hex.Toward(0.4);
  const Material material{1.0, 1.0, 1e-2};
  const MatrixXd metric = MatrixXd(RestHessian(hex.topology(), s, material));
  const MatrixXd mixed =
      MatrixXd(EvaluateExtrapolationSystem(hex.topology(), hex.s0(), s, s, material).jacobian);
  EXPECT_LT(MaxRelativeError(metric, -mixed), 1e-12);
  const reference::Derivatives ref = reference::ElasticEnergyDerivatives(hex.topology(), s, s, material);
  EXPECT_LT(MaxRelativeError(metric, MatrixXd(ref.hess_deformed)), 1e-12);
  EXPECT_LT(MaxRelativeError(metric, metric.transpose()), 1e-14);
  const MatrixXd rigid = RigidFields(s);
  EXPECT_LT((metric * rigid).cwiseAbs().maxCoeff(), 1e-11 * metric.cwiseAbs().maxCoeff() * Diagonal(s));
  const Eigen::SelfAdjointEigenSolver<MatrixXd> eigen(0.5 * (metric + metric.transpose()));
  EXPECT_GT(eigen.eigenvalues()[0], -1e-12 * eigen.eigenvalues().maxCoeff());
  // Exactly six (near-)zero eigenvalues: the rigid motions.
  EXPECT_GT(eigen.eigenvalues()[6], 1e-8 * eigen.eigenvalues().maxCoeff());
}

// The solution does not depend on the mesh's placement or scale: the bump flattening,
// moved by 1000 and scaled by 100 (like the faces, whose coordinates are ~1e3; bending
// weight scaled by 100^2 to keep the physics), gives the same shape, scaled. This also
// exercises the gauge where no vertex is within 1 of the centroid.
TEST(Extrapolation, ScaledAndMovedMeshGivesTheSameShape) {
  const Hexagon hex;
  const double scale = 100.0;
  const Eigen::RowVector3d offset(1000.0, -500.0, 200.0);
  auto transform = [&](const Positions& p) {
    Positions q = scale * p;
    q.rowwise() += offset;
    return q;
  };
  const Material material;
  const Material scaled_material{material.mu, material.lambda, material.bending_weight * scale * scale};
  for (const ExtrapolationSolver solver : {ExtrapolationSolver::kQuasiNewton, ExtrapolationSolver::kNewtonLU}) {
    ExtrapolationOptions options;
    options.solver = solver;
    ExtrapolationReport report, scaled_report;
    const Positions s0 = hex.bump, s1 = hex.Toward(0.9);
    const Positions s2 = ExtrapolateStep(hex.topology(), s0, s1, material, options, &report);
    const Positions scaled =
        ExtrapolateStep(hex.topology(), transform(s0), transform(s1), scaled_material, options, &scaled_report);
    ASSERT_TRUE(report.converged) << report.message;
    ASSERT_TRUE(scaled_report.converged) << scaled_report.message;
    // Newton's iterates scale exactly; the quasi-Newton's stop may differ by one
    // iteration (its final contraction straddles the scaled rounding floor).
    EXPECT_NEAR(scaled_report.iterations, report.iterations, solver == ExtrapolationSolver::kNewtonLU ? 0 : 1);
    EXPECT_LT(testing::AlignedDistance(transform(s2), scaled), 1e-11 * Diagonal(scaled));
  }
}

// A mesh of two components: each gets its own gauge; both solvers agree.
TEST(Extrapolation, TwoComponents) {
  const TriangleMesh plate = MakePlate(6, 5);
  const int m = static_cast<int>(plate.vertices.rows());
  Faces faces(2 * plate.faces.rows(), 3);
  faces << plate.faces, plate.faces.array() + m;
  Positions s0(2 * m, 3);
  s0 << plate.vertices, (plate.vertices.rowwise() + Eigen::RowVector3d(2.0, 0.0, 0.0));
  const Topology topology = Topology::FromFaces(faces, 2 * m);
  ASSERT_EQ(topology.num_components, 2);
  std::mt19937 rng(5);
  Positions s1 = s0;
  s1.topRows(m) = BendPlate(s0.topRows(m), 0.2);
  s1.bottomRows(m) = testing::RandomRigidMotion(BendPlate(plate.vertices, -0.15, 0.1), &rng);
  ExtrapolationReport lu_report, ceres_report;
  ExtrapolationOptions options;
  options.relative_tolerance = 1e-14;
  const Positions lu = ExtrapolateStep(topology, s0, s1, Material(), options, &lu_report);
  options.solver = ExtrapolationSolver::kCeresLeastSquares;
  const Positions ceres = ExtrapolateStep(topology, s0, s1, Material(), options, &ceres_report);
  ASSERT_TRUE(lu_report.converged) << lu_report.message;
  ASSERT_TRUE(ceres_report.converged) << ceres_report.message;
  EXPECT_LT(MaxDistance(lu, ceres), 1e-12 * Diagonal(lu));
}

// A rigid motion as the first step continues as rigid motions: zero dissipation
// (rounding level: below 1e-20 of a deformation of similar size, W ~ 5e-5) and every
// shot shape congruent to s_0 to rounding (1e-12 of the diagonal; observed ~1e-15),
// with the tolerances at the rounding floor (errors add up over the steps).
TEST(Extrapolation, RigidVariationGivesRigidMotions) {
  const Hexagon hex;
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  Positions s1 = hex.s0() * rotation.transpose();
  s1.rowwise() += Eigen::RowVector3d(0.01, -0.02, 0.03);
  ExtrapolationOptions options;
  options.relative_tolerance = 1e-14;
  options.absolute_tolerance = 1e-16;
  ShootingReport report;
  const Path path = Shoot(hex.topology(), hex.s0(), s1, 5, Material(), options, &report);
  ASSERT_TRUE(report.converged) << report.message;
  ASSERT_EQ(path.size(), 7u);
  const double deformation = ElasticEnergy(hex.topology(), hex.s0(), hex.Toward(0.05), Material()).total;
  EXPECT_LT(report.initial_energy.total, 1e-20 * deformation);
  for (const ShootingStep& step : report.steps) {
    EXPECT_LT(std::abs(step.energy.total), 1e-20 * deformation) << "s_" << step.shape;
    EXPECT_LT(testing::AlignedDistance(hex.s0(), path[step.shape]), 1e-12 * Diagonal(hex.s0())) << "s_" << step.shape;
  }
  // The motion goes on: the last shape is not where s_1 is.
  EXPECT_GT(MaxDistance(path.back(), s1), 0.05);
}

// Along a shot geodesic the energy per step W[s_{k-1}, s_k] (dissipation rate / K^2)
// stays nearly constant: within 1% of the first step over 8 steps (observed 0.4%),
// where continuing the same displacement linearly changes it by several times more.
TEST(Extrapolation, DissipationIsNearlyConstant) {
  const Hexagon hex;
  ShootingReport report;
  const int steps = 8;
  const Path path =
      Shoot(hex.topology(), hex.s0(), hex.Toward(0.1), steps, Material(), ExtrapolationOptions(), &report);
  ASSERT_TRUE(report.converged) << report.message;
  ASSERT_EQ(static_cast<int>(report.steps.size()), steps);
  const double first = report.initial_energy.total;
  double geodesic_drift = 0.0, linear_drift = 0.0;
  for (const ShootingStep& step : report.steps) {
    EXPECT_LT(std::abs(step.energy.total / first - 1.0), 1e-2) << "s_" << step.shape;
    EXPECT_NEAR(step.energy.membrane + step.energy.bending, step.energy.total, 1e-14 * first);
    geodesic_drift = std::max(geodesic_drift, std::abs(step.energy.total / first - 1.0));
    const double linear = ElasticEnergy(hex.topology(), hex.Toward(0.1 * (step.shape - 1)),
                                        hex.Toward(0.1 * step.shape), Material()).total;
    linear_drift = std::max(linear_drift, std::abs(linear / first - 1.0));
    // A handful of iterations: the default quasi-Newton's cheap ones (observed 9),
    // no Newton fallback.
    EXPECT_LE(step.solve.iterations, 12);
    EXPECT_TRUE(step.solve.fallback.empty()) << step.solve.fallback;
  }
  EXPECT_GT(linear_drift, 3.0 * geodesic_drift) << "geodesic " << geodesic_drift << ", linear " << linear_drift;
}

// Fixed vertices of s_{k+1} keep their positions in s_k exactly (bit for bit), in
// every shot shape, for both solvers.
TEST(Extrapolation, FixedVerticesKeepTheirPositions) {
  const Hexagon hex;
  const std::vector<int> boundary = BoundaryVertices(hex.topology());
  for (const ExtrapolationSolver solver : {ExtrapolationSolver::kQuasiNewton, ExtrapolationSolver::kNewtonLU,
                                           ExtrapolationSolver::kCeresLeastSquares}) {
    ExtrapolationOptions options;
    options.solver = solver;
    options.fixed.mask = VertexMask(boundary, hex.topology().num_vertices);
    ShootingReport report;
    const Positions s1 = hex.Toward(0.1);
    const Path path = Shoot(hex.topology(), hex.s0(), s1, 3, Material(), options, &report);
    ASSERT_TRUE(report.converged) << report.message;
    for (std::size_t k = 2; k < path.size(); ++k)
      for (int v : boundary)
        for (int c = 0; c < 3; ++c) ASSERT_EQ(path[k](v, c), s1(v, c)) << "s_" << k << " vertex " << v;
    // The free vertices do move.
    EXPECT_GT(MaxDistance(path.back(), s1), 0.01);
  }
}

// With most of the mesh fixed the steps model only the elements that touch a free
// vertex (ShootingReport::modelled < full), and what they solve is the full model's
// equation: F from every element (EvaluateExtrapolationSystem) vanishes on the free
// vertices to the solver's tolerance, for both the quasi-Newton and Newton.
TEST(Extrapolation, ReducedModelSolvesTheFullEquations) {
  const Hexagon hex;
  const int m = hex.topology().num_vertices;
  std::vector<bool> fixed(m, true);
  int free_vertices = 0;
  for (int v = 0; v < m; ++v)
    if (hex.s0().row(v).head<2>().norm() < 0.35) fixed[v] = false, ++free_vertices;
  ASSERT_GT(free_vertices, 10);
  ASSERT_LT(free_vertices, m / 4);
  for (const ExtrapolationSolver solver : {ExtrapolationSolver::kQuasiNewton, ExtrapolationSolver::kNewtonLU}) {
    ExtrapolationOptions options;
    options.solver = solver;
    options.fixed.mask = fixed;
    options.fixed.motion = FixedMotion::kLinear;
    ShootingReport report;
    const Path path = Shoot(hex.topology(), hex.s0(), hex.Toward(0.1), 2, Material(), options, &report);
    ASSERT_TRUE(report.converged) << report.message;
    EXPECT_LT(report.modelled.membrane_blocks, report.full.membrane_blocks / 2);
    EXPECT_LT(report.modelled.bending_blocks, report.full.bending_blocks / 2);
    EXPECT_LT(report.modelled.vertices, report.full.vertices / 2);
    EXPECT_EQ(report.modelled.variables, 3 * free_vertices);
    for (std::size_t k = 2; k < path.size(); ++k) {
      const VectorXd f =
          EvaluateExtrapolationSystem(hex.topology(), path[k - 2], path[k - 1], path[k], Material(), false).residual;
      double worst = 0.0;
      for (int v = 0; v < m; ++v)
        if (!fixed[v]) worst = std::max(worst, f.segment<3>(3 * v).cwiseAbs().maxCoeff());
      EXPECT_LE(worst, 2.0 * report.steps[k - 2].solve.tolerance) << "s_" << k;
    }
  }
}

// A variation large enough that the predictor degenerates every triangle (s_1
// compresses the flat hexagon to half its width, so the predictor has zero width):
// the predictor is shortened, and the step converges or stops cleanly, never with a
// non-finite shape.
TEST(Extrapolation, BarrierShortensThePredictor) {
  const Hexagon hex;
  Positions s1 = hex.Toward(0.1);
  s1.col(0) *= 0.5;
  for (const ExtrapolationSolver solver : {ExtrapolationSolver::kQuasiNewton, ExtrapolationSolver::kNewtonLU,
                                           ExtrapolationSolver::kCeresLeastSquares}) {
    ExtrapolationOptions options;
    options.solver = solver;
    ExtrapolationReport report;
    const Positions s2 = ExtrapolateStep(hex.topology(), hex.s0(), s1, Material(), options, &report);
    EXPECT_LT(report.predictor_scale, 1.0);
    EXPECT_TRUE(s2.allFinite());
    EXPECT_TRUE(std::isfinite(ElasticEnergy(hex.topology(), s1, s2, Material()).total));
    EXPECT_TRUE(std::isfinite(report.residual));
    if (report.converged) {
      EXPECT_LE(report.residual, report.tolerance);
    } else {
      EXPECT_FALSE(report.message.empty());
    }
    std::printf("[ barrier  ] %s: beta %g, %s after %d iterations, residual %.3g\n",
                solver == ExtrapolationSolver::kNewtonLU ? "LU" : solver == ExtrapolationSolver::kCeresLeastSquares ? "Ceres" : "quasi-Newton", report.predictor_scale,
                report.message.c_str(), report.iterations, report.residual);
    // Stopped early, the step fails cleanly: finite shape, a reason.
    options.max_iterations = 1;
    options.max_quasi_newton_iterations = 1;
    const Positions early = ExtrapolateStep(hex.topology(), hex.s0(), s1, Material(), options, &report);
    EXPECT_FALSE(report.converged);
    EXPECT_FALSE(report.message.empty());
    EXPECT_TRUE(report.termination != Termination::kConverged && report.termination != Termination::kRoundingFloor)
        << NameOf(report.termination);
    EXPECT_TRUE(early.allFinite());
  }
}

// A step that fails says which solvers it went through and where each ended, and
// whether its last iterate shrinks a triangle below a tenth of its area in s_k.
TEST(Extrapolation, AFailedStepNamesItsSolversAndACollapsingTriangle) {
  const Hexagon hex;
  Positions s1 = hex.Toward(0.1);
  s1.col(0) *= 0.5;
  ExtrapolationOptions options;
  options.max_iterations = 1;
  options.max_quasi_newton_iterations = 1;
  ExtrapolationReport report;
  const Positions early = ExtrapolateStep(hex.topology(), hex.s0(), s1, Material(), options, &report);
  ASSERT_FALSE(report.converged);
  EXPECT_EQ(report.message.rfind("Newton with LU reached the iteration limit (1) at residual ", 0), 0u)
      << report.message;
  EXPECT_NE(report.message.find(", after quasi-Newton"), std::string::npos) << report.message;
  double smallest = 1.0;
  for (int f = 0; f < hex.topology().num_faces(); ++f) {
    const auto area = [&](const Positions& x) {
      const Eigen::Vector3d p0 = x.row(hex.topology().faces(f, 0)), p1 = x.row(hex.topology().faces(f, 1)),
                            p2 = x.row(hex.topology().faces(f, 2));
      return 0.5 * (p1 - p0).cross(p2 - p0).norm();
    };
    smallest = std::min(smallest, area(early) / area(s1));
  }
  EXPECT_EQ(report.message.find("shrinks triangle") != std::string::npos, smallest < 0.1)
      << smallest << ": " << report.message;
  // The plate shot with a fifth of the way to the bent plate as its first step, eta = 1
  // (the robustness table's): its third step squeezes a triangle towards a degenerate
  // one, and no solver reaches a root.
  const Shape plate = LoadShape(testing::DataPath("plate.obj"));
  const Positions bent = LoadCompatiblePositions(testing::DataPath("plate_bent.obj"), plate.topology);
  ShootingReport shot;
  Shoot(plate.topology, plate.positions, plate.positions + 0.2 * (bent - plate.positions), 10,
        Material{1.0, 1.0, 1.0}, ExtrapolationOptions(), &shot);
  ASSERT_FALSE(shot.converged);
  const std::size_t note = shot.message.find("shrinks triangle ");
  ASSERT_NE(note, std::string::npos) << shot.message;
  const std::size_t to = shot.message.find(" to ", note);
  ASSERT_NE(to, std::string::npos) << shot.message;
  EXPECT_LT(std::stod(shot.message.substr(to + 4)), 0.1) << shot.message;
}

// With fixed vertices moving linearly (FixedMotion::kLinear, how interpolation moves
// them), shooting from the first two shapes of a masked discrete geodesic reproduces
// it: a plate bent with its whole boundary prescribed. No alignment is needed (the
// fixed vertices pin the placement). Holding them (kHold) instead gives another path.
// Observed ~1e-14 of the diagonal; asserted 1e-11.
TEST(Extrapolation, ShootingReproducesMaskedGeodesicWithLinearFixedMotion) {
  const TriangleMesh plate = MakePlate(8, 8);
  const Topology topology = Topology::FromFaces(plate.faces, static_cast<int>(plate.vertices.rows()));
  const Positions a = plate.vertices, b = BendPlate(plate.vertices, 0.6);
  const std::vector<bool> boundary = VertexMask(BoundaryVertices(topology), topology.num_vertices);
  const int num_steps = 4;
  InterpolationOptions interpolation;
  interpolation.fixed.mask = boundary;
  interpolation.relative_tolerance = 1e-12;
  InterpolationReport interpolation_report;
  const Path geodesic = Interpolate(topology, a, b, num_steps, Material(), interpolation, &interpolation_report);
  ASSERT_TRUE(interpolation_report.converged) << interpolation_report.message;
  const double diagonal = Diagonal(b);
  for (const FixedMotion motion : {FixedMotion::kLinear, FixedMotion::kHold}) {
    ExtrapolationOptions options;
    options.fixed.mask = boundary;
    options.fixed.motion = motion;
    ShootingReport report;
    const Path shot = Shoot(topology, geodesic[0], geodesic[1], num_steps - 1, Material(), options, &report);
    ASSERT_TRUE(report.converged) << report.message;
    const double distance = MaxDistance(geodesic[num_steps], shot[num_steps]) / diagonal;
    std::printf("[ masked   ] %s: shot s_K vs interpolated %.3g\n",
                motion == FixedMotion::kLinear ? "linear" : "hold", distance);
    if (motion == FixedMotion::kLinear) {
      for (int k = 2; k <= num_steps; ++k)
        EXPECT_LT(MaxDistance(geodesic[k], shot[k]) / diagonal, 1e-11) << "s_" << k;
    } else {
      EXPECT_GT(distance, 1e-3);
    }
  }
}

// Shooting from (s_0, s_1) of an interpolated discrete geodesic reproduces s_2 .. s_K
// (the paper: same Euler-Lagrange equations, unique solution), up to the rigid
// placement that each solver's gauge picks; and Exp_{s_A}(Log_{s_A}(s_B)) = s_B with
// the same K. Distances after rigid alignment, relative to the bounding-box diagonal:
// observed ~1e-14 with the interpolation's EL residual ~1e-14; asserted 1e-12. (Without
// alignment they differ by a rigid motion of ~0.1 rad per step: the interpolation
// pins its inner shapes near the linear blend, extrapolation near its predictor.)
TEST(Extrapolation, ShootingReproducesInterpolatedGeodesic) {
  const Hexagon hex;
  const int num_steps = 4;
  InterpolationOptions interpolation;
  interpolation.relative_tolerance = 1e-12;
  InterpolationReport interpolation_report;
  Path geodesic;
  const Positions velocity = Logarithm(hex.topology(), hex.s0(), hex.bump, num_steps, Material(), interpolation,
                                       &interpolation_report, &geodesic);
  ASSERT_TRUE(interpolation_report.converged) << interpolation_report.message;
  ASSERT_EQ(static_cast<int>(geodesic.size()), num_steps + 1);
  EXPECT_LT(MaxDistance(velocity, num_steps * (geodesic[1] - geodesic[0])), 1e-15);
  const double diagonal = Diagonal(hex.bump);

  ShootingReport shoot_report;
  const Path shot = Shoot(hex.topology(), geodesic[0], geodesic[1], num_steps - 1, Material(), ExtrapolationOptions(),
                          &shoot_report);
  ASSERT_TRUE(shoot_report.converged) << shoot_report.message;
  for (int k = 2; k <= num_steps; ++k) {
    const double aligned = testing::AlignedDistance(geodesic[k], shot[k]) / diagonal;
    std::printf("[ geodesic ] s_%d: shot vs interpolated %.3g (raw %.3g), EL residual %.3g\n", k, aligned,
                MaxDistance(geodesic[k], shot[k]) / diagonal, interpolation_report.el_residual);
    EXPECT_LT(aligned, 1e-12) << "s_" << k;
  }
  // The Euler-Lagrange residual of the shot path (hand-derived, path_energy.h) is at
  // the level at which interpolation stops by default (1e-10 of its initial value).
  const double shot_el = PathEulerLagrangeResidual(hex.topology(), shot, Material());
  std::printf("[ geodesic ] EL residual: shot path %.3g, interpolated %.3g (initial %.3g)\n", shot_el,
              interpolation_report.el_residual, interpolation_report.initial_el_residual);
  EXPECT_LE(shot_el, 1e-10 * interpolation_report.initial_el_residual);

  const Path exp = Exponential(hex.topology(), hex.s0(), velocity, num_steps, Material());
  ASSERT_EQ(static_cast<int>(exp.size()), num_steps + 1);
  const double end = testing::AlignedDistance(hex.bump, exp.back()) / diagonal;
  std::printf("[ geodesic ] Exp(Log(s_B)) vs s_B: %.3g\n", end);
  EXPECT_LT(end, 1e-12);
}

TEST(Extrapolation, ExponentialWithOneStepIsTheLinearStep) {
  const Hexagon hex;
  const Positions velocity = hex.bump - hex.s0();
  ShootingReport report;
  const Path path = Exponential(hex.topology(), hex.s0(), velocity, 1, Material(), ExtrapolationOptions(), &report);
  ASSERT_EQ(path.size(), 2u);
  EXPECT_EQ(MaxDistance(path[1], hex.bump), 0.0);
  EXPECT_TRUE(report.converged);
  EXPECT_TRUE(report.steps.empty());
}

TEST(Extrapolation, ProgressIsOneLinePerStep) {
  const Hexagon hex;
  ExtrapolationOptions options;
  std::vector<std::string> lines;
  options.progress = [&lines](const std::string& line) { lines.push_back(line); };
  Shoot(hex.topology(), hex.s0(), hex.Toward(0.05), 3, Material(), options);
  ASSERT_EQ(lines.size(), 3u);
  for (const std::string& line : lines) EXPECT_EQ(line.find('\n'), std::string::npos);
  EXPECT_NE(lines[0].find("s_2"), std::string::npos) << lines[0];
}

TEST(Extrapolation, BadInputThrows) {
  const Hexagon hex;
  const Positions s1 = hex.Toward(0.1);
  Positions wrong_size = s1.topRows(10);
  Positions non_finite = s1;
  non_finite(3, 1) = std::nan("");
  ExtrapolationOptions bad_mask;
  bad_mask.fixed.mask.assign(5, true);
  ExtrapolationOptions bad_tolerance;
  bad_tolerance.relative_tolerance = -1;
  EXPECT_THROW(ExtrapolateStep(hex.topology(), hex.s0(), wrong_size, Material()), Error);
  EXPECT_THROW(ExtrapolateStep(hex.topology(), non_finite, s1, Material()), Error);
  EXPECT_THROW(ExtrapolateStep(hex.topology(), hex.s0(), s1, Material(), bad_mask), Error);
  EXPECT_THROW(ExtrapolateStep(hex.topology(), hex.s0(), s1, Material(), bad_tolerance), Error);
  EXPECT_THROW(ExtrapolateStep(hex.topology(), hex.s0(), s1, Material{-1.0, 1.0, 1e-3}), Error);
  EXPECT_THROW(Shoot(hex.topology(), hex.s0(), s1, 0, Material()), Error);
  EXPECT_THROW(Exponential(hex.topology(), hex.s0(), s1 - hex.s0(), 0, Material()), Error);
  EXPECT_THROW(Exponential(hex.topology(), hex.s0(), wrong_size, 2, Material()), Error);
  EXPECT_THROW(Logarithm(hex.topology(), hex.s0(), hex.bump, 0, Material()), Error);
  // A degenerate triangle in s_k.
  Positions degenerate = s1;
  const int a = hex.topology().faces(0, 0), b = hex.topology().faces(0, 1);
  degenerate.row(b) = degenerate.row(a);
  EXPECT_THROW(ExtrapolateStep(hex.topology(), hex.s0(), degenerate, Material()), Error);
  try {
    Shoot(hex.topology(), hex.s0(), s1, -2, Material());
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("steps"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace shellspace
