// Midpoint subdivision: counts, topology invariants, coarse vertices kept, and what
// the energies of subdivided shapes must be (rigid motions: zero; affine stretches:
// the same membrane energy at every level, since its density is constant).
#include <random>

#include <gtest/gtest.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/shape.h"
#include "shellspace/subdivision.h"
#include "test_util.h"

namespace shellspace {
namespace {

using testing::DataPath;
using testing::RandomRigidMotion;

int EulerCharacteristic(const Topology& t) {
  return t.num_vertices - static_cast<int>(t.edges.size()) + t.num_faces();
}

TEST(Subdivision, CountsAndInvariants) {
  for (const char* name : {"plate.obj", "cylinder.obj", "sphere.obj"}) {
    const Shape shape = LoadShape(DataPath(name));
    const Topology& t = shape.topology;
    const SubdividedShapes one = SubdivideMidpoint(t, {shape.positions}, 1);
    EXPECT_EQ(one.topology.num_vertices, t.num_vertices + static_cast<int>(t.edges.size())) << name;
    EXPECT_EQ(one.topology.num_faces(), 4 * t.num_faces()) << name;
    EXPECT_EQ(one.topology.edges.size(), 2 * t.edges.size() + 3 * t.num_faces()) << name;
    EXPECT_EQ(EulerCharacteristic(one.topology), EulerCharacteristic(t)) << name;
    EXPECT_EQ(one.topology.boundary_loops.size(), t.boundary_loops.size()) << name;
    EXPECT_EQ(one.topology.num_components, t.num_components) << name;
    // Every boundary edge splits in two.
    EXPECT_EQ(one.topology.boundary_edges.size(), 2 * t.boundary_edges.size()) << name;
  }
}

TEST(Subdivision, CoarseVerticesKeptAndMidpointsPlaced) {
  const Shape a = LoadShape(DataPath("plate.obj"));
  const Positions b = LoadCompatiblePositions(DataPath("plate_bent.obj"), a.topology);
  const SubdividedShapes two = SubdivideMidpoint(a.topology, {a.positions, b}, 2);
  ASSERT_EQ(two.shapes.size(), 2u);
  const int n = a.topology.num_vertices;
  EXPECT_EQ(two.shapes[0].topRows(n), a.positions);
  EXPECT_EQ(two.shapes[1].topRows(n), b);
  // Level 1 vertices: the midpoints of the coarse edges, in edge order.
  for (size_t e = 0; e < a.topology.edges.size(); ++e) {
    const auto [u, v] = a.topology.edges[e];
    EXPECT_LT((two.shapes[1].row(n + e) - 0.5 * (b.row(u) + b.row(v))).norm(), 1e-15);
  }
  // Level 0 is the identity.
  const SubdividedShapes zero = SubdivideMidpoint(a.topology, {b}, 0);
  EXPECT_EQ(zero.topology.num_vertices, n);
  EXPECT_EQ(zero.shapes[0], b);
}

TEST(Subdivision, EnergiesOfRigidMotionsAndAffineStretches) {
  std::mt19937 rng(8);
  const Shape a = LoadShape(DataPath("hexagon.obj"));
  const Material material{1.0, 1.0, 0.1};
  Positions stretched = a.positions;
  stretched.col(0) *= 1.2;
  stretched.col(1) += 0.3 * a.positions.col(0);  // shear
  const SubdividedShapes fine = SubdivideMidpoint(a.topology, {a.positions, stretched}, 1);
  const Positions moved = RandomRigidMotion(fine.shapes[0], &rng);
  const EnergySplit rigid = ElasticEnergy(fine.topology, fine.shapes[0], moved, material);
  EXPECT_LT(std::abs(rigid.total), 1e-12);
  // A flat affine map: constant membrane density, no bending, at both levels.
  const EnergySplit coarse_w = ElasticEnergy(a.topology, a.positions, stretched, material);
  const EnergySplit fine_w = ElasticEnergy(fine.topology, fine.shapes[0], fine.shapes[1], material);
  ASSERT_GT(coarse_w.membrane, 1e-3);
  EXPECT_NEAR(fine_w.membrane, coarse_w.membrane, 1e-12 * coarse_w.membrane);
  EXPECT_LT(std::abs(fine_w.bending), 1e-12);
}

TEST(Subdivision, RejectsBadInput) {
  const Shape a = LoadShape(DataPath("plate.obj"));
  EXPECT_THROW(SubdivideMidpoint(a.topology, {a.positions}, -1), Error);
  EXPECT_THROW(SubdivideMidpoint(a.topology, {a.positions.topRows(10)}, 1), Error);
}

}  // namespace
}  // namespace shellspace
