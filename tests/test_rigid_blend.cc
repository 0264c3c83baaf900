// The rigid blend (rigid_blend.h): rigid motions followed exactly, A and B at the ends,
// fixed vertices on the linear blend, and a 2 pi twist carried as a turn where the
// linear blend collapses the shell.
#include <cmath>

#include <gtest/gtest.h>
#include <Eigen/Geometry>

#include "shellspace/path_energy.h"
#include "shellspace/procedural.h"
#include "shellspace/rigid_blend.h"
#include "shellspace/topology.h"

namespace shellspace {
namespace {

Topology TopologyOf(const TriangleMesh& mesh) {
  return Topology::FromFaces(mesh.faces, static_cast<int>(mesh.vertices.rows()));
}

double TriangleArea(const Topology& topology, const Positions& p, int f) {
  const Eigen::Vector3d a = p.row(topology.faces(f, 0)), b = p.row(topology.faces(f, 1)), c = p.row(topology.faces(f, 2));
  return 0.5 * (b - a).cross(c - a).norm();
}

// The smallest ratio over the triangles of its area in x to the smaller of A's and B's.
double SmallestAreaRatio(const Topology& topology, const Positions& x, const Positions& a, const Positions& b) {
  double ratio = 1e300;
  for (int f = 0; f < topology.num_faces(); ++f)
    ratio = std::min(ratio, TriangleArea(topology, x, f) /
                                std::min(TriangleArea(topology, a, f), TriangleArea(topology, b, f)));
  return ratio;
}

// B a rigid motion of A (a turn of 3 rad, close to pi, and a translation): every inner
// shape is A turned by t 3 rad about its centroid, which moves linearly.
TEST(RigidBlend, FollowsARigidMotionExactly) {
  const TriangleMesh cylinder = MakeCylinder(12, 6);
  const Topology topology = TopologyOf(cylinder);
  const Eigen::Vector3d axis = Eigen::Vector3d(1.0, 2.0, 0.5).normalized();
  const double angle = 3.0;
  const Eigen::RowVector3d translation(1.0, -2.0, 3.0);
  const Positions& a = cylinder.vertices;
  const Positions b = (a * Eigen::AngleAxisd(angle, axis).toRotationMatrix().transpose()).rowwise() + translation;
  const int K = 4;
  const Path path = RigidBlendPath(topology, a, b, K);
  ASSERT_EQ(static_cast<int>(path.size()), K + 1);
  EXPECT_EQ(path.front(), a);
  EXPECT_EQ(path.back(), b);
  const Eigen::RowVector3d centroid_a = a.colwise().mean(), centroid_b = b.colwise().mean();
  for (int k = 1; k < K; ++k) {
    const double t = double(k) / K;
    const Eigen::Matrix3d turn = Eigen::AngleAxisd(t * angle, axis).toRotationMatrix();
    const Positions expected = ((a.rowwise() - centroid_a) * turn.transpose()).rowwise() +
                               ((1.0 - t) * centroid_a + t * centroid_b);
    EXPECT_LT((path[k] - expected).cwiseAbs().maxCoeff(), 1e-12) << "k = " << k;
  }
}

// Fixed vertices sit on the linear blend; at t -> 0 and 1 the blend tends to A and B.
TEST(RigidBlend, FixedVerticesOnTheLinearBlendAndEndsReached) {
  const TriangleMesh plate = MakePlate(8, 8);
  const Topology topology = TopologyOf(plate);
  const Positions& a = plate.vertices;
  const Positions b = RollPlate(a, M_PI);
  std::vector<bool> fixed(a.rows(), false);
  for (int v = 0; v < a.rows(); ++v) fixed[v] = a(v, 0) < 1e-12;  // the edge x = 0
  const int K = 200;
  const Path path = RigidBlendPath(topology, a, b, K, fixed);
  for (int k : {1, K / 2, K - 1})
    for (int v = 0; v < a.rows(); ++v)
      if (fixed[v]) EXPECT_EQ(path[k].row(v), Blend(a, b, double(k) / K).row(v)) << "k = " << k << ", v = " << v;
  // One step in from either end, the shapes are within O(1/K) of A and B.
  const double size = (a.colwise().maxCoeff() - a.colwise().minCoeff()).norm();
  EXPECT_LT((path[1] - a).cwiseAbs().maxCoeff(), 10.0 * size / K);
  EXPECT_LT((path[K - 1] - b).cwiseAbs().maxCoeff(), 10.0 * size / K);
  EXPECT_THROW(RigidBlendPath(topology, a, b, 0), Error);
  EXPECT_THROW(RigidBlendPath(topology, a, b, 2, std::vector<bool>(3, false)), Error);
}

// A cylinder twisted by 2 pi about its axis: halfway, the linear blend of opposite
// points meets on the axis (triangles collapse); the rigid blend turns each ring by
// about pi and keeps every triangle at least half its area.
TEST(RigidBlend, CarriesATwoPiTwistAsATurn) {
  const TriangleMesh cylinder = MakeCylinder(32, 16);
  const Topology topology = TopologyOf(cylinder);
  const Positions& a = cylinder.vertices;
  const Positions b = TwistCylinder(a, 2 * M_PI);
  EXPECT_LT(LinearBlendAreaRatio(topology, a, b, 2), 1e-3);
  const Path path = RigidBlendPath(topology, a, b, 4);
  for (int k = 1; k < 4; ++k) EXPECT_GT(SmallestAreaRatio(topology, path[k], a, b), 0.5) << "k = " << k;
  // The middle ring (z = 1/2 of the unit height) turns by pi / 2 at t = 1/2 in the
  // twist; the rigid blend turns it the same way to within a tenth of a turn.
  const Positions& mid = path[2];
  for (int v = 0; v < a.rows(); ++v) {
    if (std::abs(a(v, 2) - 0.5) > 1e-9) continue;
    const double turned = std::atan2(mid(v, 1), mid(v, 0)) - std::atan2(a(v, 1), a(v, 0));
    const double off = std::remainder(turned - M_PI / 2, 2 * M_PI);
    EXPECT_LT(std::abs(off), 0.1 * M_PI) << "vertex " << v;
  }
}

// The linear blend's area ratio against a direct count: a rigid translation keeps
// every area (1), a plate rolled by pi shrinks the middle triangles.
TEST(RigidBlend, LinearBlendAreaRatio) {
  const TriangleMesh plate = MakePlate(8, 8);
  const Topology topology = TopologyOf(plate);
  const Positions& a = plate.vertices;
  EXPECT_NEAR(LinearBlendAreaRatio(topology, a, a.rowwise() + Eigen::RowVector3d(3.0, 0.0, 1.0), 4), 1.0, 1e-12);
  const Positions rolled = RollPlate(a, M_PI);
  EXPECT_LT(LinearBlendAreaRatio(topology, a, rolled, 2), 0.1);
  EXPECT_EQ(LinearBlendAreaRatio(topology, a, rolled, 1), 1.0);
}

}  // namespace
}  // namespace shellspace
