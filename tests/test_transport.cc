// Schild's ladder: parallelograms, transport along paths, combination, holonomy and
// geodesic triangles, against exact properties (identity, rigid equivariance,
// reversibility) and the convergence of the ladder's discretization error.
#include <cmath>
#include <cstdio>
#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "shellspace/eigenmodes.h"
#include "shellspace/procedural.h"
#include "shellspace/reference.h"
#include "shellspace/shape.h"
#include "shellspace/transport.h"
#include "test_util.h"

namespace shellspace {
namespace {

using testing::AlignedDistance;

double MaxNorm(const Positions& d) { return d.rowwise().norm().maxCoeff(); }

// Small meshes: the hexagon (331 vertices) and its bump, the plate (441) and its
// bent and rolled versions. The geodesics of these tests are short (tiny energies),
// where Newton's line search on E stalls at E's rounding level; Ceres' Gauss-Newton
// on the exact least-squares form converges (transport.h).
struct Fixture : public ::testing::Test {
  void SetUp() override {
    Shape hexagon = LoadShape(testing::DataPath("hexagon.obj"));
    topology = hexagon.topology;
    flat = hexagon.positions;
    bump = LoadCompatiblePositions(testing::DataPath("hexagon_bump.obj"), topology);
    options.num_steps = 2;
    options.interpolation.solver = InterpolationSolver::kCeresTrustRegion;
    // Ceres' Gauss-Newton stalls at Euler-Lagrange residuals of ~1e-10 .. 3e-9 on these
    // short geodesics (measured); Interpolate's absolute tolerance goes just above.
    options.interpolation.absolute_tolerance = 5e-9;
  }
  Topology topology;
  Positions flat, bump;
  Material material{1.0, 1.0, 1e-3};
  TransportOptions options;
};

using TransportTest = Fixture;

TEST_F(TransportTest, ZeroVariationIsTheIdentity) {
  // C = A: the extrapolation from the midpoint solves the midpoint's own
  // Euler-Lagrange equation, so s_D = s_B to solver tolerance (exactly, up to it).
  options.interpolation.absolute_tolerance = 1e-10;  // reached on these geodesics
  for (int steps : {2, 4}) {
    options.num_steps = steps;
    const Path base = Geodesic(topology, flat, Blend(flat, bump, 0.6), 2, material, options);
    const TransportResult r = Transport(topology, base, flat, material, options);
    ASSERT_TRUE(r.converged) << r.message;
    // solver tolerance: EL residuals <= 1e-10 move positions by ~1e-9 here
    EXPECT_LT(MaxNorm(r.shape - base.back()), 1e-8) << "K = " << steps;
    EXPECT_LT(MaxNorm(r.variation), 1e-8);
  }
}

TEST_F(TransportTest, ConstantPathErrorIsThirdOrderInTheVariation) {
  // Along s -> s the ladder returns s_C only up to its discretization error (W is not
  // symmetric: the geodesic C -> A is not A -> C reversed). Measured here: the error
  // falls by ~8 per halving of the variation, i.e. O(|v|^3), O(|v|^2) relative.
  // The variation as it is (eps = 1), whatever its size.
  options.epsilon = 1.0;
  const Positions v = bump - flat;
  std::vector<double> errors;
  for (double scale : {0.2, 0.1, 0.05}) {
    const Positions c = flat + scale * v;
    const TransportResult r = Transport(topology, {flat, flat}, c, material, options);
    ASSERT_TRUE(r.converged) << r.message;
    errors.push_back(MaxNorm(r.shape - c));
    std::printf("variation %.3f: constant-path error %.3e (relative %.3e)\n", scale, errors.back(),
                errors.back() / (scale * MaxNorm(v)));
  }
  for (size_t i = 1; i < errors.size(); ++i) {
    const double order = std::log2(errors[i - 1] / errors[i]);
    EXPECT_GT(order, 2.5) << "halving " << i;
  }
  EXPECT_LT(errors.back() / (0.05 * MaxNorm(v)), 1e-4);
}

TEST_F(TransportTest, AutomaticEpsilonBoundsTheErrorOfALargeVariation) {
  // The whole bump carried along the constant path flat, flat, flat: the exact result
  // is the variation itself. As it is (eps = 1) the ladder misses it by more than the
  // automatic eps's target; the automatic eps meets the target, and its estimate
  // bounds the error it measures.
  const Path constant = {flat, flat, flat};
  auto relative_error = [&](const TransportResult& r) { return (r.shape - bump).norm() / (bump - flat).norm(); };
  options.epsilon = 1.0;
  const TransportResult as_is = Transport(topology, constant, bump, material, options);
  ASSERT_TRUE(as_is.converged) << as_is.message;
  EXPECT_TRUE(std::isnan(as_is.epsilon_error));
  EXPECT_GT(relative_error(as_is), options.epsilon_tolerance);
  options.epsilon.reset();
  const TransportResult automatic = Transport(topology, constant, bump, material, options);
  ASSERT_TRUE(automatic.converged) << automatic.message;
  std::printf("eps 1: error %.3e; automatic eps %g: error %.3e, estimate %.3e, %d trial rungs\n",
              relative_error(as_is), automatic.epsilon, relative_error(automatic), automatic.epsilon_error,
              automatic.epsilon_trials);
  EXPECT_LT(automatic.epsilon, 1.0);
  EXPECT_GE(automatic.epsilon, 1e-2);
  EXPECT_GE(automatic.epsilon_trials, 1);
  EXPECT_LE(automatic.epsilon_error, options.epsilon_tolerance);
  EXPECT_LE(relative_error(automatic), automatic.epsilon_error);
}

TEST_F(TransportTest, EquivariantUnderRigidMotionOfThePath) {
  // The discrete geodesic s -> R s has inner shapes congruent to s, so the transport
  // along it and along s -> s give congruent results. With the variation as it is
  // (eps = 1): a scaled variation is added to s_B in s_A's frame (the flat target
  // s_B + eps (s_C - s_A) of the alignment), which a large rotation of the path makes
  // differ by a linearized rotation of the whole shape over eps.
  options.epsilon = 1.0;
  const Eigen::Matrix3d rotation = Eigen::AngleAxisd(1.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  const Positions moved = (bump * rotation.transpose()).rowwise() + Eigen::RowVector3d(0.3, -0.2, 0.5);
  const Positions c = Blend(bump, flat, 0.2);
  const TransportResult along_constant = Transport(topology, {bump, bump}, c, material, options);
  const TransportResult along_motion = Transport(topology, {bump, moved}, c, material, options);
  ASSERT_TRUE(along_constant.converged && along_motion.converged);
  EXPECT_LT(AlignedDistance(along_constant.shape, along_motion.shape), 1e-8);
  // and the result sits on the moved shape, not on the original
  EXPECT_LT(MaxNorm(RigidlyAligned(along_constant.shape, along_motion.shape) - along_motion.shape), 1e-8);
  EXPECT_GT(MaxNorm(along_motion.shape - along_constant.shape), 0.1);
}

TEST_F(TransportTest, ForthAndBackReturnsTheVariation) {
  // Along the 2-step geodesic flat -> 0.5 bump and back along the reversed path, with
  // a variation of the size of one step: returns to within the ladder's error, bounded
  // here by 1e-2 of the variation (measured 1e-3 .. 1e-4; it is O(|v|^2) relative).
  options.num_steps = 4;
  const Path base = Geodesic(topology, flat, Blend(flat, bump, 0.5), 2, material, options);
  const Positions c = Blend(flat, bump, 0.1) + 0.1 * (bump - flat).rowwise().reverse();
  const TransportResult forth = Transport(topology, base, c, material, options);
  ASSERT_TRUE(forth.converged) << forth.message;
  const Path reversed(base.rbegin(), base.rend());
  const TransportResult back = Transport(topology, reversed, forth.shape, material, options);
  ASSERT_TRUE(back.converged) << back.message;
  const double size = MaxNorm(c - flat), error = AlignedDistance(back.shape, c);
  std::printf("forth and back: error %.3e of a variation %.3e (transported one changed by %.3e)\n", error, size,
              MaxNorm(forth.variation - (c - flat)));
  EXPECT_LT(error, 1e-2 * size);
  // a non-trivial transport: the variation did change along the way
  EXPECT_GT(MaxNorm(forth.variation - (c - flat)), 10 * error);
}

TEST_F(TransportTest, TinyVariationsOnANearlyFlatRegionAreTransportedAsDisplacements) {
  // Along a short path (a low bump), with the variation scaled by eps: as eps -> 0 the
  // transported displacement converges; on this nearly flat region it is the
  // displacement itself up to a small relative change.
  const Positions low = Blend(flat, bump, 0.1);
  const Positions c = flat + 0.5 * (bump - flat).rowwise().reverse();  // an in-plane-ish variation
  std::vector<double> change;
  for (double eps : {1e-1, 1e-2, 1e-3}) {
    options.epsilon = eps;
    const TransportResult r = Transport(topology, {flat, low}, c, material, options);
    ASSERT_TRUE(r.converged) << r.message;
    change.push_back(MaxNorm(r.variation - (c - flat)) / MaxNorm(c - flat));
    std::printf("eps %.0e: relative change of the displacement %.3e\n", eps, change.back());
  }
  EXPECT_LT(change.back(), 0.05);
  // converging: successive differences shrink
  EXPECT_LT(std::abs(change[2] - change[1]), std::abs(change[1] - change[0]) + 1e-6);
}

TEST_F(TransportTest, ParallelogramRejectsOddSteps) {
  options.num_steps = 3;
  EXPECT_THROW(GeodesicParallelogram(topology, flat, bump, flat, material, options), Error);
  options.num_steps = 2;
  options.epsilon = 0.0;
  EXPECT_THROW(Transport(topology, {flat, bump}, flat, material, options), Error);
  // The ladder's fixed vertices move linearly only.
  options.epsilon = 1.0;
  options.fixed.motion = FixedMotion::kHold;
  EXPECT_THROW(GeodesicParallelogram(topology, flat, bump, flat, material, options), Error);
}

TEST_F(TransportTest, FixedVerticesFollowTheFlatParallelogram) {
  std::vector<bool> fixed(topology.num_vertices, false);
  for (int v : topology.boundary_loops.at(0)) fixed[v] = true;
  options.fixed.mask = fixed;
  const Positions b = Blend(flat, bump, 0.5), c = Blend(flat, bump, 0.3);
  const Positions d = GeodesicParallelogram(topology, flat, b, c, material, options);
  for (int v = 0; v < topology.num_vertices; ++v)
    if (fixed[v]) EXPECT_LT((d.row(v) - (b.row(v) + c.row(v) - flat.row(v))).norm(), 1e-14);
}

TEST_F(TransportTest, CombineMethodsAgreeToFirstOrder) {
  const Positions first = Blend(flat, bump, 0.3);
  const Positions second = flat + 0.3 * (bump - flat).rowwise().reverse();
  Positions results[3];
  const CombineMethod methods[3] = {CombineMethod::kParallelogram, CombineMethod::kSecondAlongFirst,
                                    CombineMethod::kFirstAlongSecond};
  for (int i = 0; i < 3; ++i) {
    const CombineResult r = Combine(topology, flat, first, second, methods[i], 2, material, options);
    ASSERT_TRUE(r.transport.converged) << r.transport.message;
    results[i] = r.transport.shape;
  }
  const double linear_scale = MaxNorm(first - flat) + MaxNorm(second - flat);
  for (int i = 0; i < 3; ++i) {
    // near the flat sum s' + s'' - s, far closer than the variations' size
    EXPECT_LT(AlignedDistance(results[i], first + second - flat), 0.1 * linear_scale) << i;
  }
}

TEST_F(TransportTest, HolonomyVanishesOnACollapsedTriangleAndShrinksWithTheTriangle) {
  Shape plate = LoadShape(testing::DataPath("plate.obj"));
  const Positions bent = LoadCompatiblePositions(testing::DataPath("plate_bent.obj"), plate.topology);
  const Positions rolled = LoadCompatiblePositions(testing::DataPath("plate_rolled.obj"), plate.topology);
  const Positions& p = plate.positions;
  Positions c = p;
  for (int v = 0; v < c.rows(); ++v)
    c(v, 2) += 0.05 * std::sin(M_PI * p(v, 0)) * std::sin(M_PI * p(v, 1));  // a bump of the plate
  options.epsilon = 0.1;
  // Newton: Ceres' Gauss-Newton stalls above the tolerance on some rungs of this
  // ladder (2e-8, function tolerance), depending on rounding of the inputs.
  options.interpolation.solver = InterpolationSolver::kNewton;
  auto holonomy = [&](const Positions& q, const Positions& r) {
    const HolonomyResult h = Holonomy(plate.topology, {p, q, r}, c, 2, material, options);
    EXPECT_TRUE(h.transport.converged) << h.transport.message;
    return h.distance / h.variation_norm;
  };
  const double full = holonomy(Blend(p, bent, 0.25), Blend(p, rolled, 0.25));
  const double half = holonomy(Blend(p, bent, 0.125), Blend(p, rolled, 0.125));
  // collapsed: the third vertex on the first edge's line
  const double collapsed = holonomy(Blend(p, bent, 0.25), Blend(p, bent, 0.125));
  std::printf("relative holonomy: triangle %.3e, half-size %.3e, collapsed %.3e\n", full, half, collapsed);
  EXPECT_GT(full, 0.0);
  EXPECT_LT(half, 0.5 * full);        // ~ area: expect ~1/4
  EXPECT_LT(collapsed, 0.2 * full);
}

TEST_F(TransportTest, TriangleBarycenterIsStationaryAndEquidistantForASymmetricTriangle) {
  // Vertices on one ray (flat, half bump, bump): a degenerate triangle whose
  // barycenter lies near the middle vertex.
  const TriangleResult tri =
      GeodesicTriangle(topology, {flat, Blend(flat, bump, 0.5), bump}, 2, 2, material, options);
  EXPECT_TRUE(tri.converged) << tri.message;
  // E >= L^2 per spoke, equality at equidistribution
  double sum_squares = 0.0;
  for (double d : tri.vertex_distances) sum_squares += d * d;
  EXPECT_NEAR(tri.objective, sum_squares, 1e-3 * tri.objective);
  // collinear vertices (one geodesic): the barycenter lies near the middle vertex
  EXPECT_LT(tri.vertex_distances[1], 0.5 * tri.vertex_distances[0]);
  ASSERT_EQ(tri.points.size(), 3u);
  for (const TriangleEdgePoint& point : tri.points) {
    std::printf("edge %d t %.2f: d(M, P) %.6e, flat %.6e\n", point.edge, point.t, point.distance, point.flat);
    EXPECT_GT(point.distance, 0.0);
  }
}

TEST_F(TransportTest, TriangleBarycenterOfAGenericTriangleIsStationaryAndOrderIndependent) {
  // Three shapes not on one geodesic: two bumps of different size and a displacement
  // in another direction.
  const std::array<Positions, 3> vertices = {flat, Blend(flat, bump, 0.6),
                                             flat + 0.4 * (bump - flat).rowwise().reverse()};
  const TriangleResult tri = GeodesicTriangle(topology, vertices, 2, 2, material, options);
  ASSERT_TRUE(tri.converged) << tri.message;
  // Stationarity of sum_i E[M -> v_i] in M, with the spokes' inner shapes optimal:
  // K sum_i d1 W[M, (spoke_i)_1] = 0 (hand-derived gradient, reference.h). W is
  // invariant under rigid motions of either argument, so the gauge removed from M
  // takes nothing from this condition.
  reference::Selection selection;
  selection.hessians = false;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(3 * topology.num_vertices);
  double largest = 0.0;
  for (const Path& spoke : tri.spokes) {
    ASSERT_EQ(spoke.size(), 3u);
    EXPECT_LT(MaxNorm(spoke.front() - tri.barycenter), 1e-15);
    const Eigen::VectorXd g =
        reference::ElasticEnergyDerivatives(topology, spoke[0], spoke[1], material, selection).grad_undeformed;
    sum += g;
    largest = std::max(largest, g.lpNorm<Eigen::Infinity>());
  }
  std::printf("generic triangle: |sum_i d1 W| %.3e, largest term %.3e, distances %.4e %.4e %.4e\n",
              sum.lpNorm<Eigen::Infinity>(), largest, tri.vertex_distances[0], tri.vertex_distances[1],
              tri.vertex_distances[2]);
  EXPECT_LT(sum.lpNorm<Eigen::Infinity>(), 1e-6 * largest);
  // A genuine triangle: the barycenter is at a positive distance from every vertex.
  for (double d : tri.vertex_distances) EXPECT_GT(d, 0.05 * tri.edge_lengths[0]);
  // The barycenter does not depend on the order of the vertices.
  const TriangleResult rotated =
      GeodesicTriangle(topology, {vertices[1], vertices[2], vertices[0]}, 2, 2, material, options);
  ASSERT_TRUE(rotated.converged) << rotated.message;
  EXPECT_LT(testing::AlignedDistance(rotated.barycenter, tri.barycenter), 1e-6 * MaxNorm(bump - flat));
  EXPECT_NEAR(rotated.objective, tri.objective, 1e-8 * tri.objective);
}

TEST(RigidAlignment, RecoversAMotion) {
  std::mt19937 rng(3);
  const Positions a = testing::Perturb(MakeHexagon(3).vertices, 0.1, &rng);
  const Positions b = testing::RandomRigidMotion(a, &rng);
  EXPECT_LT(MaxNorm(RigidlyAligned(b, a) - a), 1e-12);
  Eigen::VectorXd w = Eigen::VectorXd::LinSpaced(a.rows(), 0.5, 2.0);
  EXPECT_LT(MaxNorm(RigidlyAligned(b, a, w) - a), 1e-12);
}

}  // namespace
}  // namespace shellspace
