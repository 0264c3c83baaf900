// The rigid-motion gauge: which vertices are pinned, the subspace manifold, and that
// the pinned Hessian is non-singular exactly where the metric is (kernel = rigid
// motions, so pinning 6 coordinates per component leaves a positive definite matrix).
#include <algorithm>
#include <numeric>
#include <random>

#include <gtest/gtest.h>
#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "shellspace/gauge.h"
#include "shellspace/procedural.h"
#include "shellspace/reference.h"
#include "shellspace/vertex_selection.h"
#include "test_util.h"

namespace shellspace {
namespace {

int Count(const VertexDofs& d, int dims) { return static_cast<int>(std::count(d.dims.begin(), d.dims.end(), dims)); }

// P: the 3m x num_dofs matrix whose columns are the vertices' DOF basis vectors.
Eigen::MatrixXd DofBasis(const VertexDofs& d) {
  const int m = static_cast<int>(d.dims.size());
  Eigen::MatrixXd p = Eigen::MatrixXd::Zero(3 * m, d.num_dofs);
  for (int v = 0; v < m; ++v) p.block(3 * v, d.offset[v], 3, d.dims[v]) = d.basis[v].leftCols(d.dims[v]);
  return p;
}

// The smallest eigenvalue of P^T H P relative to the largest, H the metric at `shape`.
double ReducedMetricConditioning(const Topology& topology, const Positions& shape, const VertexDofs& d) {
  const auto ref = reference::ElasticEnergyDerivatives(topology, shape, shape, Material{1, 1, 1e-2});
  const Eigen::MatrixXd p = DofBasis(d);
  const Eigen::MatrixXd reduced = p.transpose() * Eigen::MatrixXd(ref.hess_deformed) * p;
  const Eigen::VectorXd ev = Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>(reduced).eigenvalues();
  return ev.minCoeff() / ev.maxCoeff();
}

TEST(Gauge, PinsSixCoordinatesPerFreeComponent) {
  std::mt19937 rng(2);
  const TriangleMesh plate = MakePlate(5, 4);
  const Topology topology = Topology::FromFaces(plate.faces, plate.vertices.rows());
  const Positions shape = testing::Perturb(BendPlate(plate.vertices, 1.0, 0.5), 0.02, &rng);
  const VertexDofs d = ChooseVertexDofs(topology, shape, {});
  EXPECT_EQ(Count(d, 0), 1);
  EXPECT_EQ(Count(d, 1), 1);
  EXPECT_EQ(Count(d, 2), 1);
  EXPECT_EQ(d.num_dofs, 3 * topology.num_vertices - 6);
  // Orthonormal bases; B's direction points from A to B.
  const auto [a, b, c] = d.gauge_vertices[0];
  EXPECT_EQ(d.dims[a], 0);
  EXPECT_EQ(d.dims[b], 1);
  EXPECT_EQ(d.dims[c], 2);
  for (int v = 0; v < topology.num_vertices; ++v)
    EXPECT_LT((d.basis[v].transpose() * d.basis[v] - Eigen::Matrix3d::Identity()).norm(), 1e-14);
  const Eigen::Vector3d ab = (shape.row(b) - shape.row(a)).transpose().normalized();
  EXPECT_NEAR(std::abs(d.basis[b].col(0).dot(ab)), 1.0, 1e-14);
  // Exactly the kernel is removed: the reduced metric is positive definite.
  EXPECT_GT(ReducedMetricConditioning(topology, shape, d), 1e-8);
  // Without the gauge the metric is singular.
  const VertexDofs all = ChooseVertexDofs(topology, shape, {}, false);
  EXPECT_EQ(all.num_dofs, 3 * topology.num_vertices);
  EXPECT_LT(ReducedMetricConditioning(topology, shape, all), 1e-13);
}

TEST(Gauge, IndependentOfTheScaleAndPlaceOfTheShape) {
  // The faces are in units of 1e2 to 1e3: the choice of A, B and C must not depend on
  // the coordinates' magnitude (a regression: A's score was compared with -1).
  const TriangleMesh plate = MakePlate(5, 4);
  const Topology topology = Topology::FromFaces(plate.faces, plate.vertices.rows());
  std::mt19937 rng(8);
  const Positions bent = testing::Perturb(BendPlate(plate.vertices, 1.0, 0.5), 0.05, &rng);  // no ties
  const VertexDofs unit = ChooseVertexDofs(topology, bent, {});
  for (double scale : {1e-4, 1e4}) {
    const Positions shape = (scale * bent).rowwise() + Eigen::RowVector3d(300, -200, 100);
    const VertexDofs d = ChooseVertexDofs(topology, shape, {});
    EXPECT_EQ(d.num_dofs, 3 * topology.num_vertices - 6) << scale;
    EXPECT_EQ(d.gauge_vertices[0], unit.gauge_vertices[0]) << scale;
  }
}

TEST(Gauge, FixedVerticesTakeThePlaceOfThePins) {
  const TriangleMesh hexagon = MakeHexagon(3);
  const Topology topology = Topology::FromFaces(hexagon.faces, hexagon.vertices.rows());
  const Positions shape = AddBump(hexagon.vertices, 0.3, 0.5);
  const int m = topology.num_vertices;
  // One fixed vertex: it is A; B and C are still pinned (3 rotations left).
  std::vector<bool> one(m, false);
  one[0] = true;
  VertexDofs d = ChooseVertexDofs(topology, shape, one);
  EXPECT_EQ(d.num_dofs, 3 * m - 3 - 3);
  EXPECT_GT(ReducedMetricConditioning(topology, shape, d), 1e-8);
  // Two fixed vertices: one rotation left, C pinned.
  std::vector<bool> two = one;
  two[5] = true;
  d = ChooseVertexDofs(topology, shape, two);
  EXPECT_EQ(d.num_dofs, 3 * m - 6 - 1);
  EXPECT_GT(ReducedMetricConditioning(topology, shape, d), 1e-8);
  // The boundary loop: no rotation is left, nothing else is pinned.
  const std::vector<int> boundary = BoundaryVertices(topology);
  d = ChooseVertexDofs(topology, shape, VertexMask(boundary, m));
  EXPECT_EQ(d.num_dofs, 3 * (m - static_cast<int>(boundary.size())));
}

TEST(Gauge, EveryComponentGetsItsOwnGauge) {
  // Two disjoint plates: 6 pinned coordinates each, reduced metric definite.
  const TriangleMesh plate = MakePlate(3, 3);
  const int n = plate.vertices.rows();
  Faces faces(2 * plate.faces.rows(), 3);
  faces << plate.faces, plate.faces.array() + n;
  Positions shape(2 * n, 3);
  shape << BendPlate(plate.vertices, 0.8, 0.3), plate.vertices.rowwise() + Eigen::RowVector3d(3, 0, 1);
  const Topology topology = Topology::FromFaces(faces, 2 * n);
  ASSERT_EQ(topology.num_components, 2);
  const VertexDofs d = ChooseVertexDofs(topology, shape, {});
  EXPECT_EQ(d.num_dofs, 3 * 2 * n - 12);
  EXPECT_GT(ReducedMetricConditioning(topology, shape, d), 1e-9);
}

TEST(Gauge, SubspaceManifoldPlusMinus) {
  Eigen::Matrix3d basis = Eigen::Quaterniond(0.3, -0.2, 0.9, 0.1).normalized().toRotationMatrix();
  for (int dims : {1, 2}) {
    const SubspaceManifold manifold(basis, dims);
    const double x[3] = {0.1, -2.0, 3.0}, delta[2] = {0.7, -0.4};
    double y[3], back[2], plus_jacobian[6], minus_jacobian[6];
    ASSERT_TRUE(manifold.Plus(x, delta, y));
    ASSERT_TRUE(manifold.Minus(y, x, back));
    for (int i = 0; i < dims; ++i) EXPECT_NEAR(back[i], delta[i], 1e-15);
    ASSERT_TRUE(manifold.PlusJacobian(x, plus_jacobian));
    ASSERT_TRUE(manifold.MinusJacobian(x, minus_jacobian));
    // Minus' Jacobian is a left inverse of Plus' (dims x 3 times 3 x dims = I).
    Eigen::Map<Eigen::Matrix<double, -1, -1, Eigen::RowMajor>> p(plus_jacobian, 3, dims), q(minus_jacobian, dims, 3);
    EXPECT_LT((q * p - Eigen::MatrixXd::Identity(dims, dims)).norm(), 1e-15);
  }
  EXPECT_THROW(SubspaceManifold(basis, 3), Error);
}

}  // namespace
}  // namespace shellspace
