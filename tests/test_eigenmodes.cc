// Metric eigenmodes: the metric matrix from both Hessian sources, the eigen equation,
// M-orthonormality, exclusion of the rigid motions, agreement with a dense solver,
// and shooting along a mode.
#include <cmath>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "shellspace/eigenmodes.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/extrapolation.h"
#include "shellspace/metric.h"
#include "shellspace/procedural.h"
#include "shellspace/shape.h"
#include "test_util.h"

namespace shellspace {
namespace {

Eigen::Map<const Eigen::VectorXd> Flat(const Positions& p) { return {p.data(), p.size()}; }

// The 6 infinitesimal rigid motions of `shape` (translations, rotations w x p), 3m x 6.
Eigen::MatrixXd RigidMotions(const Positions& shape) {
  Eigen::MatrixXd r = Eigen::MatrixXd::Zero(shape.size(), 6);
  for (int v = 0; v < shape.rows(); ++v) {
    const Eigen::Vector3d p = shape.row(v);
    for (int a = 0; a < 3; ++a) {
      r(3 * v + a, a) = 1.0;
      const Eigen::Vector3d w = Eigen::Vector3d::Unit(a).cross(p);
      r.block<3, 1>(3 * v, 3 + a) = w;
    }
  }
  return r;
}

TEST(Eigenmodes, HandDerivedAndAutodiffMetricsAgree) {
  const Shape hexagon = LoadShape(testing::DataPath("hexagon_bump.obj"));
  const Material material{1.0, 1.0, 1e-2};
  const Eigen::SparseMatrix<double> hand = MetricMatrix(hexagon.topology, hexagon.positions, material);
  const Eigen::SparseMatrix<double> jets =
      MetricMatrix(hexagon.topology, hexagon.positions, material, HessianSource::kAutodiff);
  EXPECT_LT((Eigen::MatrixXd(hand) - Eigen::MatrixXd(jets)).cwiseAbs().maxCoeff(),
            1e-10 * Eigen::MatrixXd(hand).cwiseAbs().maxCoeff());
  // the metric annihilates the rigid motions (paper Theorem 2)
  const Eigen::MatrixXd rigid = RigidMotions(hexagon.positions);
  EXPECT_LT((hand * rigid).cwiseAbs().maxCoeff(), 1e-10 * Eigen::MatrixXd(hand).cwiseAbs().maxCoeff());
}

TEST(Eigenmodes, GeneralizedModesSatisfyTheEigenEquationAndExcludeRigidMotions) {
  const Shape shape = LoadShape(testing::DataPath("hexagon_bump.obj"));
  const Material material{1.0, 1.0, 1e-3};
  EigenmodeOptions options;
  options.num_modes = 8;
  const Eigenmodes e = MetricEigenmodes(shape.topology, shape.positions, material, options);
  const Eigen::SparseMatrix<double> g = MetricMatrix(shape.topology, shape.positions, material);
  ASSERT_EQ(e.values.size(), 8);
  ASSERT_EQ(e.rigid_values.size(), 6);
  ASSERT_EQ(e.modes.size(), 8u);
  EXPECT_GT(e.values[0], 0.0);
  // six near-zero eigenvalues, far below the first non-trivial one
  EXPECT_LT(e.rigid_values.cwiseAbs().maxCoeff(), 1e-9 * e.values[0]);
  const Eigen::MatrixXd rigid = RigidMotions(shape.positions);
  for (int i = 0; i < 8; ++i) {
    if (i > 0) EXPECT_GE(e.values[i], e.values[i - 1]);
    const Eigen::VectorXd v = Flat(e.modes[i]);
    const Eigen::VectorXd gv = g * v, mv = e.mass.cwiseProduct(v);
    EXPECT_LT((gv - e.values[i] * mv).norm(), 1e-8 * gv.norm()) << "mode " << i;
    // M-orthonormal
    for (int j = 0; j <= i; ++j)
      EXPECT_NEAR(Flat(e.modes[j]).dot(mv), i == j ? 1.0 : 0.0, 1e-9) << i << ", " << j;
    // M-orthogonal to every rigid motion: they were excluded
    EXPECT_LT((rigid.transpose() * mv).cwiseAbs().maxCoeff(), 1e-8 * rigid.norm());
  }
  // the mass is the lumped area: it sums to 3 x the surface area
  EXPECT_NEAR(e.mass.sum() / 3.0, LumpedVertexAreas(shape.topology, shape.positions).sum(), 1e-12);
}

TEST(Eigenmodes, AgreeWithADenseSolverOnASmallMesh) {
  const TriangleMesh mesh = MakeHexagon(2);
  const Topology topology = Topology::FromFaces(mesh.faces, static_cast<int>(mesh.vertices.rows()));
  const Positions shape = AddBump(mesh.vertices, 0.3, 0.8);
  const Material material{1.0, 2.0, 1e-2};
  for (bool generalized : {true, false}) {
    EigenmodeOptions options;
    options.num_modes = 5;
    options.generalized = generalized;
    const Eigenmodes e = MetricEigenmodes(topology, shape, material, options);
    const Eigen::MatrixXd g = Eigen::MatrixXd(MetricMatrix(topology, shape, material));
    const Eigen::GeneralizedSelfAdjointEigenSolver<Eigen::MatrixXd> dense(g, Eigen::MatrixXd(e.mass.asDiagonal()));
    for (int i = 0; i < 5; ++i)
      EXPECT_NEAR(e.values[i], dense.eigenvalues()[6 + i], 1e-9 * dense.eigenvalues()[6 + i])
          << (generalized ? "generalized " : "plain ") << i;
    EXPECT_LT(dense.eigenvalues().head(6).cwiseAbs().maxCoeff(), 1e-9 * dense.eigenvalues()[6]);
  }
}

TEST(Eigenmodes, ShootingAlongAModeDissipatesItsEigenvalue) {
  // W[s, s + h] = g(h, h) + O(|h|^3) = lambda |h|_M^2 for h along a mode; shooting
  // along it keeps the dissipation nearly constant (paper Figs. 8, 9).
  const Shape shape = LoadShape(testing::DataPath("hexagon_bump.obj"));
  const Material material{1.0, 1.0, 1e-3};
  EigenmodeOptions options;
  options.num_modes = 2;
  const Eigenmodes e = MetricEigenmodes(shape.topology, shape.positions, material, options);
  const int steps = 5;
  const double amplitude = 0.05;  // |v|_M
  ShootingReport report;
  const Path path = Exponential(shape.topology, shape.positions, amplitude * e.modes[1], steps, material,
                                ExtrapolationOptions(), &report);
  ASSERT_TRUE(report.converged) << report.message;
  const double expected = e.values[1] * amplitude * amplitude / (steps * steps);
  EXPECT_NEAR(report.initial_energy.total, expected, 0.02 * expected);
  for (const ShootingStep& step : report.steps) EXPECT_NEAR(step.energy.total, expected, 0.1 * expected);
}

TEST(Eigenmodes, RejectsBadInput) {
  const Shape shape = LoadShape(testing::DataPath("hexagon.obj"));
  EigenmodeOptions options;
  options.num_modes = 0;
  EXPECT_THROW(MetricEigenmodes(shape.topology, shape.positions, Material(), options), Error);
  options.num_modes = 3 * shape.topology.num_vertices;
  EXPECT_THROW(MetricEigenmodes(shape.topology, shape.positions, Material(), options), Error);
}

}  // namespace
}  // namespace shellspace
