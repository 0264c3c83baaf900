// Numerical stability at the extremes: bending weights from 1e-10 to 1e2,
// tiny and identical end shapes, huge deformations, near-degenerate triangles, scale,
// many steps, and unusual topologies. Each test asserts the specific property of its
// extreme (convergence with its Euler-Lagrange residual, an energy value or scaling
// law, finiteness and positive triangle areas), on meshes of at most a few hundred
// vertices so that each runs in seconds.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "shellspace/elastic_energy.h"
#include "shellspace/extrapolation.h"
#include "shellspace/gauge.h"
#include "shellspace/interpolation.h"
#include "shellspace/metric.h"
#include "shellspace/path_energy.h"
#include "shellspace/procedural.h"
#include "shellspace/rigid_blend.h"
#include "shellspace/topology.h"
#include "test_util.h"

namespace shellspace {
namespace {

struct Scene {
  Topology topology;
  Positions a, b;
};

Scene MakeScene(const TriangleMesh& mesh, const Positions& b) {
  return {Topology::FromFaces(mesh.faces, static_cast<int>(mesh.vertices.rows())), mesh.vertices, b};
}

// The plate: 11 x 11 vertices on the unit square, bent along x by 0.6 rad.
Scene BentPlate() {
  const TriangleMesh plate = MakePlate(10, 10);
  return MakeScene(plate, BendPlate(plate.vertices, 0.6));
}

double Diagonal(const Positions& p) { return (p.colwise().maxCoeff() - p.colwise().minCoeff()).norm(); }

double TriangleArea(const Topology& topology, const Positions& p, int f) {
  const Eigen::Vector3d a = p.row(topology.faces(f, 0)), b = p.row(topology.faces(f, 1)), c = p.row(topology.faces(f, 2));
  return 0.5 * (b - a).cross(c - a).norm();
}

double MeshArea(const Topology& topology, const Positions& p) {
  double area = 0.0;
  for (int f = 0; f < topology.num_faces(); ++f) area += TriangleArea(topology, p, f);
  return area;
}

// Every shape finite, every triangle of positive finite area, every step's W finite.
void ExpectHealthyPath(const Topology& topology, const Path& path, const Material& material, const std::string& what) {
  for (size_t k = 0; k < path.size(); ++k) {
    ASSERT_TRUE(path[k].allFinite()) << what << ": s_" << k << " is not finite";
    for (int f = 0; f < topology.num_faces(); ++f) {
      const double area = TriangleArea(topology, path[k], f);
      ASSERT_TRUE(std::isfinite(area) && area > 0.0) << what << ": s_" << k << " triangle " << f << " area " << area;
    }
    if (k > 0) {
      const double w = ElasticEnergy(topology, path[k - 1], path[k], material).total;
      ASSERT_TRUE(std::isfinite(w)) << what << ": W[s_" << k - 1 << ", s_" << k << "] = " << w;
    }
  }
}

// The EL residual of the linear blend: the scale the solver's relative tolerance uses.
double LinearBlendResidual(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                           const Material& material) {
  Path linear(num_steps + 1);
  for (int k = 0; k <= num_steps; ++k) linear[k] = Blend(a, b, double(k) / num_steps);
  return PathEulerLagrangeResidual(topology, linear, material);
}

// Converged, with the EL residual recomputed on the returned path at most the
// solver's tolerance (InterpolationOptions defaults, relative to the linear blend,
// with `slack` for the rounding floor the Newton solver may stop at instead).
void ExpectConverged(const Scene& s, const Path& path, int num_steps, const Material& material,
                     const InterpolationReport& report, double slack, const std::string& what) {
  ASSERT_EQ(static_cast<int>(path.size()), num_steps + 1) << what;
  EXPECT_TRUE(report.converged) << what << ": " << report.message;
  const double el = PathEulerLagrangeResidual(s.topology, path, material);
  EXPECT_EQ(el, report.el_residual) << what;
  const InterpolationOptions defaults;
  const double tolerance =
      std::max(defaults.relative_tolerance * LinearBlendResidual(s.topology, s.a, s.b, num_steps, material),
               defaults.absolute_tolerance);
  EXPECT_LE(el, slack * tolerance) << what << ": " << report.message;
}

// ---------------------------------------------------------------------------------
// Bending weight from 1e-10 to 1e2 of the membrane (thickness 1e-5 .. 10).

// E_eta = min over paths of (membrane + eta bending) path energies, each of which is
// non-decreasing in eta, so E_eta is non-decreasing in eta; converged geodesics must
// show that (to their tolerance: 1e-9 relative slack). The path stays finite with
// positive areas at every weight. (eta = 1e2 is the case that used to crawl through
// ~240 Gauss-Newton iterations and stall at EL ~1e-7; see path_newton.cc.)
TEST(Extremes, BendingWeightFromTinyToHuge) {
  const Scene s = BentPlate();
  const int K = 4;
  double previous_energy = 0.0;
  for (double eta : {1e-10, 1e-7, 1e-4, 1e-2, 1.0, 1e2}) {
    const Material material{1.0, 1.0, eta};
    InterpolationReport report;
    const Path path = Interpolate(s.topology, s.a, s.b, K, material, InterpolationOptions(), &report);
    const std::string what = "eta " + std::to_string(eta);
    ExpectConverged(s, path, K, material, report, eta < 10 ? 10.0 : 100.0, what);
    ExpectHealthyPath(s.topology, path, material, what);
    EXPECT_GE(report.path_energy, previous_energy * (1 - 1e-9)) << what;
    previous_energy = report.path_energy;
  }
}

// A membrane compressed by 30% with almost no bending stiffness (eta = 1e-10, no
// continuation) wrinkles: its path energy is not convex and Newton's Hessian is
// indefinite at many iterates. Given too few iterations the solve must say so, with
// its residual and why; given enough, it converges (90 iterations measured).
TEST(Extremes, WrinklingMembraneConvergesOrSaysWhy) {
  const TriangleMesh plate = MakePlate(10, 10);
  Positions b = plate.vertices;
  b.col(0) *= 0.7;
  for (int v = 0; v < b.rows(); ++v) b(v, 2) += 0.02 * std::sin(7.0 * b(v, 0) + 3.0 * b(v, 1));
  const Scene s = MakeScene(plate, b);
  const Material material{1.0, 1.0, 1e-10};
  InterpolationOptions options;
  options.continuation_levels = 0;
  options.max_iterations = 20;
  InterpolationReport report;
  Path path = Interpolate(s.topology, s.a, s.b, 2, material, options, &report);
  EXPECT_FALSE(report.converged);
  EXPECT_EQ(report.el_residual, PathEulerLagrangeResidual(s.topology, path, material));
  EXPECT_GT(report.el_residual, 1e-12);
  EXPECT_EQ(report.termination, Termination::kMaxIterations) << report.message;
  // The message explains why: the Hessian's indefiniteness.
  EXPECT_NE(report.message.find("Hessian was indefinite"), std::string::npos) << report.message;
  ExpectHealthyPath(s.topology, path, material, "20 iterations");
  options.max_iterations = 200;
  path = Interpolate(s.topology, s.a, s.b, 2, material, options, &report);
  ExpectConverged(s, path, 2, material, report, 10.0, "200 iterations");
  ExpectHealthyPath(s.topology, path, material, "200 iterations");
}

// A bending-dominated roll (a 9 x 9-vertex plate rolled by 3 pi / 2, eta / edge^2 = 640):
// the geodesic of W does not bend the plate isometrically but first narrows it along the
// rolling axis, where hinges are cheap (W weights a hinge by |e|^2 / A of the
// undeformed shape). Converged, its midpoint has less area than the ends; stopped early,
// the message names that compression and does not advise a larger bending weight, which
// makes it harder.
TEST(Extremes, BendingDominatedRollCompressesAndSaysSo) {
  const TriangleMesh plate = MakePlate(8, 8);
  const Scene s = MakeScene(plate, RollPlate(plate.vertices, 1.5 * M_PI));
  const Material material{1.0, 1.0, 10.0};
  InterpolationOptions options;
  options.max_iterations = 3;
  InterpolationReport report;
  Path path = Interpolate(s.topology, s.a, s.b, 2, material, options, &report);
  ASSERT_FALSE(report.converged);
  EXPECT_EQ(report.iterations, 3);
  // Every step taken was indefinite, and only those count (not the one computed at the limit).
  EXPECT_NE(report.message.find("indefinite at 3 of 3 iterations"), std::string::npos) << report.message;
  EXPECT_NE(report.message.find("compresses the shell"), std::string::npos) << report.message;
  EXPECT_EQ(report.message.find("larger bending weight"), std::string::npos) << report.message;
  // From the linear blend (continuation or not) 300 iterations do not converge; from
  // the rigid blend (automatic here: the linear blend shrinks triangles to below a
  // tenth) or the elastic averages it takes tens.
  options.max_iterations = 300;
  path = Interpolate(s.topology, s.a, s.b, 2, material, options, &report);
  ExpectConverged(s, path, 2, material, report, 10.0, "default");
  ExpectHealthyPath(s.topology, path, material, "default");
  EXPECT_LE(report.iterations + report.coarse_iterations, 100) << report.message;
  EXPECT_LT(MeshArea(s.topology, path[1]), 0.8 * MeshArea(s.topology, s.a));
  options.initial_path = InitialPath::kElasticAverages;
  path = Interpolate(s.topology, s.a, s.b, 2, material, options, &report);
  ExpectConverged(s, path, 2, material, report, 10.0, "elastic averages");
  EXPECT_LE(report.iterations + report.coarse_iterations, 100) << report.message;
  options.initial_path = InitialPath::kLinear;
  options.continuation_levels = 0;
  options.initial_guess = {s.a, Blend(s.a, s.b, 0.5), s.b};
  Interpolate(s.topology, s.a, s.b, 2, material, options, &report);
  EXPECT_FALSE(report.converged) << "the linear blend: " << report.message;
}

// Where the linear blend collapses triangles the solve starts from the rigid blend
// (rigid_blend.h). A cylinder twisted by 2 pi: the linear blend's midpoint puts
// opposite points of the middle ring on the axis, so Newton could not start ("the
// initial path has a degenerate triangle").
TEST(Extremes, TwoPiTwistStartsFromTheRigidBlend) {
  const TriangleMesh cylinder = MakeCylinder(32, 16);
  const Scene s = MakeScene(cylinder, TwistCylinder(cylinder.vertices, 2 * M_PI));
  const Material material{1.0, 1.0, 1e-4};
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.a, s.b, 2, material, InterpolationOptions(), &report);
  ExpectConverged(s, path, 2, material, report, 1.0, "2 pi twist");
  ExpectHealthyPath(s.topology, path, material, "2 pi twist");
  EXPECT_LE(report.iterations + report.coarse_iterations, 30) << report.message;
}

// The same twist of a coarser, stiffer shell (eta / edge^2 about 40: bending-
// dominated, so the elastic averages start, each from the rigid blend's shape). The
// linear blend's residual, 1e30 from the membrane barrier, would make any path
// "converged" at once; the tolerance's scale is the rigid blend's residual instead.
TEST(Extremes, TwoPiTwistOfAStiffShellConverges) {
  const TriangleMesh cylinder = MakeCylinder(16, 8);
  const Scene s = MakeScene(cylinder, TwistCylinder(cylinder.vertices, 2 * M_PI));
  const Material material{1.0, 1.0, 1.0};
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.a, s.b, 2, material, InterpolationOptions(), &report);
  ASSERT_TRUE(report.converged) << report.message;
  ExpectHealthyPath(s.topology, path, material, "2 pi twist, eta = 1");
  const double scale = PathEulerLagrangeResidual(s.topology, RigidBlendPath(s.topology, s.a, s.b, 2), material);
  EXPECT_LE(report.tolerance, InterpolationOptions().relative_tolerance * scale);
  EXPECT_LE(report.el_residual, report.tolerance);
  EXPECT_GT(report.iterations, 0);
  EXPECT_LE(report.iterations + report.coarse_iterations, 300) << report.message;
}

// A 41 x 41 plate rolled by pi at eta = 1e-6 (membrane-dominated: the geodesic is
// nearly an isometric roll). From the linear blend, which shrinks the middle
// triangles to 2% of their area, Newton stalls in the valley of the wrinkled membrane
// after some 70 iterations; the rigid blend is nearly the roll itself.
TEST(Extremes, MembraneDominatedRollStartsFromTheRigidBlend) {
  const TriangleMesh plate = MakePlate(40, 40);
  const Scene s = MakeScene(plate, RollPlate(plate.vertices, M_PI));
  const Material material{1.0, 1.0, 1e-6};
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.a, s.b, 2, material, InterpolationOptions(), &report);
  ExpectConverged(s, path, 2, material, report, 1.0, "roll");
  EXPECT_LE(report.iterations + report.coarse_iterations, 10) << report.message;
}

// A stall above the tolerance says whether it is the residual's rounding level or
// an ill-conditioned valley in which E still falls (an 11 x 11 plate rolled by
// 3 pi / 2 at eta = 1e-8, one continuation level: Newton's steps stop halving EL at
// about 1e2 of the tolerance while E falls by ~1e-7 of itself per three steps, far
// above its rounding).
TEST(Extremes, StallAboveTheToleranceNamesItsCause) {
  const TriangleMesh plate = MakePlate(10, 10);
  const Scene s = MakeScene(plate, RollPlate(plate.vertices, 1.5 * M_PI));
  const Material material{1.0, 1.0, 1e-8};
  InterpolationOptions options;
  options.continuation_levels = 1;
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.a, s.b, 2, material, options, &report);
  ASSERT_FALSE(report.converged) << report.message;
  EXPECT_EQ(report.termination, Termination::kStalled) << report.message;
  EXPECT_NE(report.message.find("ill-conditioned valley"), std::string::npos) << report.message;
  EXPECT_EQ(report.message.find("stalled at its rounding level"), std::string::npos) << report.message;
  ExpectHealthyPath(s.topology, path, material, "stalled");
}

// ---------------------------------------------------------------------------------
// Tiny deformations and identical end shapes.

// For B = A + d with |d| = 1e-9 of the mesh size, W[s, s + u] = 1/2 u^T G u + O(|u|^3)
// (G = Hess_2 W at rest, RestHessian; twice the metric) and the geodesic is the linear blend up to
// O(|d|^2), so E = K sum_k W(d / K) = 1/2 d^T G d (1 + O(|d|)). Rounding in the edge
// vectors (eps relative to a strain of 1e-9) limits the agreement to ~1e-7.
TEST(Extremes, TinyDeformationFollowsTheMetric) {
  const Scene s = BentPlate();
  const Material material{1.0, 1.0, 1e-2};
  const int K = 4;
  std::mt19937 rng(7);
  const double size = Diagonal(s.b);
  const Eigen::SparseMatrix<double> metric = RestHessian(s.topology, s.b, material);
  for (double amplitude : {1e-9, 1e-8}) {
    const Positions d = testing::Perturb(Positions::Zero(s.b.rows(), 3), amplitude * size, &rng);
    const Positions b = s.b + d;
    const Eigen::Map<const Eigen::VectorXd> v(d.data(), d.size());
    const double expected = 0.5 * v.dot(metric * v);
    InterpolationOptions options;
    options.absolute_tolerance = 0.0;  // solve, do not stop on the absolute floor
    InterpolationReport report;
    const Path path = Interpolate(s.topology, s.b, b, K, material, options, &report);
    const std::string what = "amplitude " + std::to_string(amplitude);
    EXPECT_TRUE(report.converged) << what << ": " << report.message;
    EXPECT_LE(report.iterations, 2) << what;
    EXPECT_LE(report.coarse_iterations, 4) << what;
    ExpectHealthyPath(s.topology, path, material, what);
    EXPECT_NEAR(report.path_energy / expected, 1.0, 1e-6) << what << ": E " << report.path_energy;
  }
}

// Identical end shapes: the zero-energy path, found without an iteration, every shape
// equal to A to rounding (the blend (1 - t) A + t A rounds).
TEST(Extremes, IdenticalEndShapesGiveTheConstantPath) {
  const Scene s = BentPlate();
  const Material material{1.0, 1.0, 1e-2};
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.b, s.b, 4, material, InterpolationOptions(), &report);
  EXPECT_TRUE(report.converged) << report.message;
  EXPECT_EQ(report.iterations, 0);
  EXPECT_EQ(report.coarse_iterations, 0);
  EXPECT_LT(report.path_energy, 1e-28);
  EXPECT_GE(report.path_energy, 0.0);
  for (const Positions& shape : path) EXPECT_LE((shape - s.b).cwiseAbs().maxCoeff(), 4e-16 * Diagonal(s.b));
}

// ---------------------------------------------------------------------------------
// Huge deformations.

TEST(Extremes, PlateRolledIntoANearlyClosedCylinder) {
  const TriangleMesh plate = MakePlate(10, 10);
  const Scene s = MakeScene(plate, RollPlate(plate.vertices, 0.97 * 2 * M_PI));
  const Material material{1.0, 1.0, 1e-2};
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.a, s.b, 4, material, InterpolationOptions(), &report);
  ExpectConverged(s, path, 4, material, report, 10.0, "rolled");
  ExpectHealthyPath(s.topology, path, material, "rolled");
}

TEST(Extremes, CylinderTwistedBeyondAFullTurn) {
  const TriangleMesh cylinder = MakeCylinder(16, 8);
  const Scene s = MakeScene(cylinder, TwistCylinder(cylinder.vertices, 400.0 * M_PI / 180.0));
  const Material material{1.0, 1.0, 1e-2};
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.a, s.b, 4, material, InterpolationOptions(), &report);
  ExpectConverged(s, path, 4, material, report, 10.0, "twisted");
  ExpectHealthyPath(s.topology, path, material, "twisted");
}

// Two unit right triangles on the hinge (0,0,0)-(1,0,0), the second one folded about
// it by `angle` (the signed dihedral angle of the hinge is +-angle).
Positions FoldedPair(double angle) {
  Positions p(4, 3);
  p << 0, 0, 0, 1, 0, 0, 0.5, 1, 0, 0.5, -std::cos(angle), -std::sin(angle);
  return p;
}

// Folding a hinge rigidly is isometric: along the uniform rotation the membrane energy
// is zero and each of the K steps bends by theta / K, so E = eta w theta^2 with
// w = 3 |e|^2 / (A1 + A2) = 3 (both triangles have area 1/2). The geodesic can only do
// better (by stretching the triangles so that w shrinks), and not by much with a
// stiff membrane. Folds beyond pi/2 (3 pi / 4), and from +0.8 pi to -0.8 pi, which the
// short way (the energy wraps angle differences into (-pi, pi]) passes through pi:
// theta = 0.4 pi, not 1.6 pi.
TEST(Extremes, HingesFoldedBeyondAQuarterTurnAndThroughPi) {
  const Faces faces = (Faces(2, 3) << 0, 1, 2, 1, 0, 3).finished();
  const Topology topology = Topology::FromFaces(faces, 4);
  ASSERT_EQ(topology.hinges.size(), 1u);
  const Material material{1.0, 1.0, 1e-2};
  struct Fold {
    double from, to, theta;
  };
  for (const Fold& fold : {Fold{0.0, 0.75 * M_PI, 0.75 * M_PI}, Fold{0.8 * M_PI, -0.8 * M_PI, 0.4 * M_PI}}) {
    const Scene s{topology, FoldedPair(fold.from), FoldedPair(fold.to)};
    InterpolationReport report;
    const Path path = Interpolate(topology, s.a, s.b, 4, material, InterpolationOptions(), &report);
    const std::string what = "fold " + std::to_string(fold.from) + " -> " + std::to_string(fold.to);
    ExpectConverged(s, path, 4, material, report, 10.0, what);
    ExpectHealthyPath(topology, path, material, what);
    const double isometric = material.bending_weight * 3.0 * fold.theta * fold.theta;
    EXPECT_LE(report.path_energy, isometric * (1 + 1e-9)) << what;
    EXPECT_GE(report.path_energy, 0.95 * isometric) << what;
  }
}

// ---------------------------------------------------------------------------------
// Near-degenerate triangles.

// The plate with its grid row y = 0.5 moved to y = 0.4 + gap: the row of 20 triangles
// between y = 0.4 and 0.4 + gap has aspect ratio 0.1 / gap and area 0.05 gap.
Positions SliverPlate(const Positions& plate, double gap) {
  Positions p = plate;
  for (int v = 0; v < p.rows(); ++v)
    if (std::abs(p(v, 1) - 0.5) < 1e-12) p(v, 1) = 0.4 + gap;
  return p;
}

// Slivers of aspect ratio 1e6 (gap 1e-7) and of area 1e-14 of the mesh area (gap 2e-13,
// aspect 5e11), in the undeformed shape, in the deformed shape, and in both: the solve
// converges or says it did not, but never returns a non-finite shape or a collapsed
// triangle (the membrane barrier holds, the line search steps back). One extrapolation
// step from each sliver pair: the same. Observed: slivers only in B converge (5-6
// iterations); slivers only in A (the sliver must open 1e6-fold) do not within 200
// iterations (so the limit is 30 here, to stay fast), and say why: the report names
// the triangle whose area changes beyond 1e3-fold between A and B (interpolation.cc,
// SliverNote; SliverInTheStartShapeConvergesUpToAspectRatio1e3 has the limit);
// slivers in both, and slivers of width 2e-13 in A, have a rounding floor 2 eps |H| |x|
// above their whole initial EL residual (the sliver hinges' Hessian grows like
// 1 / gap^3: floor 3.4e5 against EL 184 at gap 1e-7, 3.6e20 against 3.9e18 at 2e-13
// in A). Within the floor only E can tell a minimum (path_newton.cc): the blend of
// slivers in both at gap 2e-13 is accepted (E resolves no decrease), at gap 1e-7 E
// still decreases (not converged in 30, said so), and the 2e-13 blend in A, which
// used to be accepted at once as "converged" with E = 3.6e11, is iterated (E 8.9e10
// after 30) and reported not converged with both notes. One extrapolation
// step: slivers in A with gap 2e-13 end in a failed line search (reported, finite);
// the others converge.
TEST(Extremes, NearDegenerateTrianglesNeverCollapse) {
  const TriangleMesh plate = MakePlate(10, 10);
  const Topology topology = Topology::FromFaces(plate.faces, static_cast<int>(plate.vertices.rows()));
  const Material material{1.0, 1.0, 1e-2};
  for (double gap : {1e-7, 2e-13}) {
    const Positions sliver = SliverPlate(plate.vertices, gap);
    double smallest = 1.0;
    for (int f = 0; f < topology.num_faces(); ++f) smallest = std::min(smallest, TriangleArea(topology, sliver, f));
    EXPECT_NEAR(smallest / MeshArea(topology, sliver), 0.05 * gap, 1e-3 * gap);
    struct Case {
      const char* name;
      Positions a, b;
    };
    const Case cases[] = {{"undeformed", sliver, BendPlate(plate.vertices, 0.6)},
                          {"deformed", plate.vertices, BendPlate(sliver, 0.6)},
                          {"both", sliver, BendPlate(sliver, 0.6)}};
    for (const Case& c : cases) {
      const std::string what = std::string(c.name) + ", gap " + std::to_string(gap);
      InterpolationOptions options;
      options.max_iterations = 30;
      InterpolationReport report;
      const Path path = Interpolate(topology, c.a, c.b, 4, material, options, &report);
      ExpectHealthyPath(topology, path, material, what);
      if (std::string(c.name) == "deformed") EXPECT_TRUE(report.converged) << what << ": " << report.message;
      // Slivers that must open 1e6-fold or more: not converged, and the report names the
      // triangle. With gap 2e-13 the rounding floor exceeds the whole initial residual,
      // and E shows that the start is no minimum: said too, never "converged".
      if (std::string(c.name) == "undeformed") {
        EXPECT_FALSE(report.converged) << what;
        EXPECT_NE(report.message.find("changes its area"), std::string::npos) << what << ": " << report.message;
        // Whether an iterate gets within its rounding floor depends on the path the
        // solve takes, which differs with the last bits of the platform's arithmetic:
        // on an AMD EPYC (FMA libm) the coarse K = 2 solve starts at EL 7.5e10 against
        // a floor of 0.107 and opens the sliver faster (E 3.6e11 -> ~700 in 30
        // iterations), and no iterate is within its floor. Either way the stop is
        // explained: an iterate within its rounding floor that E showed not to be a
        // minimum, or the iteration limit.
        if (gap < 1e-12)
          EXPECT_TRUE(report.termination == Termination::kRoundingFloorUnverified ||
                      report.termination == Termination::kMaxIterations)
              << what << ": " << report.message;
      }
      if (!report.converged) EXPECT_FALSE(report.message.empty()) << what;
      EXPECT_TRUE(std::isfinite(report.el_residual)) << what;
      EXPECT_TRUE(std::isfinite(report.path_energy)) << what;
      // One extrapolation step continuing a small part of the same deformation.
      ExtrapolationReport step;
      const Positions s1 = Blend(c.a, c.b, 0.1);
      const Positions s2 = ExtrapolateStep(topology, c.a, s1, material, ExtrapolationOptions(), &step);
      ExpectHealthyPath(topology, {c.a, s1, s2}, material, what + ", extrapolation");
      EXPECT_TRUE(std::isfinite(step.residual)) << what;
    }
  }
}

// The limit for slivers in the start shape only (they must open to the regular
// triangles of B; plate, K = 4, default options): gap 1e-4 (aspect ratio 1e3, area
// 5e-6 of the mesh area, opening 1e3-fold) converges; measured: 6 iterations after
// 190 on the coarse level, while gap 1e-5 (aspect 1e4) stalls at EL ~1e3 after 200
// iterations with E within 1e-2 of its trend, and its report carries the sliver note.
TEST(Extremes, SliverInTheStartShapeConvergesUpToAspectRatio1e3) {
  const TriangleMesh plate = MakePlate(10, 10);
  const Scene s = MakeScene(plate, BendPlate(plate.vertices, 0.6));
  const Scene sliver{s.topology, SliverPlate(plate.vertices, 1e-4), s.b};
  const Material material{1.0, 1.0, 1e-2};
  InterpolationReport report;
  const Path path = Interpolate(sliver.topology, sliver.a, sliver.b, 4, material, InterpolationOptions(), &report);
  ExpectConverged(sliver, path, 4, material, report, 10.0, "gap 1e-4 in A");
  ExpectHealthyPath(sliver.topology, path, material, "gap 1e-4 in A");
  // Converged, so no sliver note, although the area changes 1e3-fold.
  EXPECT_EQ(report.message.find("changes its area"), std::string::npos) << report.message;
}

// ---------------------------------------------------------------------------------
// Scale.

// Scaling every shape by s: the membrane energy sum_t A_t Wd(g_t^{-1} g~_t) scales with
// the areas A_t (s^2; G_t is scale-free), the bending energy sum_e 3 |e|^2 / (A1 + A2)
// (theta_e - theta~_e)^2 is scale-free (docs/energies.md). With eta -> s^2
// eta, W -> s^2 W for every pair of shapes, so E -> s^2 E and the geodesic of the
// scaled scene is the scaled geodesic. The default absolute tolerance (1e-12) is not
// scale-free (EL residuals scale with s), so it is off here: both solves then stop
// on the same relative criterion.
TEST(Extremes, ScaledSceneGivesTheScaledPath) {
  const Scene s = BentPlate();
  const Material material{1.0, 1.0, 1e-2};
  const int K = 4;
  InterpolationOptions options;
  options.absolute_tolerance = 0.0;
  InterpolationReport unit_report;
  const Path unit = Interpolate(s.topology, s.a, s.b, K, material, options, &unit_report);
  ASSERT_TRUE(unit_report.converged) << unit_report.message;
  for (double scale : {1e-4, 1e4}) {
    const Material scaled{1.0, 1.0, material.bending_weight * scale * scale};
    InterpolationReport report;
    const Path path = Interpolate(s.topology, scale * s.a, scale * s.b, K, scaled, options, &report);
    const std::string what = "scale " + std::to_string(scale);
    ASSERT_TRUE(report.converged) << what << ": " << report.message;
    EXPECT_NEAR(report.path_energy / (scale * scale * unit_report.path_energy), 1.0, 1e-10) << what;
    for (int k = 0; k <= K; ++k)
      EXPECT_LT(testing::AlignedDistance(scale * unit[k], path[k]), 1e-9 * scale * Diagonal(s.b)) << what << " s_" << k;
  }
}

// ---------------------------------------------------------------------------------
// Many steps.

TEST(Extremes, SixtyFourSteps) {
  const Scene s = BentPlate();
  const Material material{1.0, 1.0, 1e-2};
  const int K = 64;
  InterpolationReport report;
  const Path path = Interpolate(s.topology, s.a, s.b, K, material, InterpolationOptions(), &report);
  ExpectConverged(s, path, K, material, report, 10.0, "K = 64");
  ExpectHealthyPath(s.topology, path, material, "K = 64");
  EXPECT_LE(report.iterations, 10) << report.message;
  // Equidistributed: E = L^2 up to the discretization (W_k equal to ~1e-3).
  EXPECT_NEAR(report.path_energy / (report.length * report.length), 1.0, 1e-3);
}

// Along a shot geodesic W[s_{k-1}, s_k] is nearly constant (the dissipation is
// equidistributed). 50 small steps (1/50 of the bend each) and 3 large ones (1/2 of
// it, the paper's Figure 2 regime, where the time discretization is coarse).
TEST(Extremes, ManySmallAndFewLargeExtrapolationSteps) {
  const Scene s = BentPlate();
  const Material material{1.0, 1.0, 1e-2};
  struct Regime {
    int steps;
    double first, drift;
  };
  for (const Regime& regime : {Regime{50, 0.02, 0.02}, Regime{3, 0.5, 0.1}}) {
    ShootingReport report;
    const Path path = Shoot(s.topology, s.a, Blend(s.a, s.b, regime.first), regime.steps, material,
                            ExtrapolationOptions(), &report);
    const std::string what = std::to_string(regime.steps) + " steps";
    ASSERT_TRUE(report.converged) << what << ": " << report.message;
    ASSERT_EQ(static_cast<int>(path.size()), regime.steps + 2) << what;
    ExpectHealthyPath(s.topology, path, material, what);
    const double first = report.initial_energy.total;
    double drift = 0.0;
    for (const ShootingStep& step : report.steps) drift = std::max(drift, std::abs(step.energy.total / first - 1.0));
    EXPECT_LT(drift, regime.drift) << what;
  }
}

// ---------------------------------------------------------------------------------
// Topologies.

// W of an equilateral triangle of area A0 scaled by r: G = r^2 I,
// Wd = mu r^2 + lambda r^4 / 4 - (2 mu + lambda) log r - mu - lambda / 4.
double ScaledTriangleDensity(double r, const Material& m) {
  return m.mu * r * r + 0.25 * m.lambda * std::pow(r, 4) - (2 * m.mu + m.lambda) * std::log(r) - m.mu - 0.25 * m.lambda;
}

// A single triangle (no hinge, 3 DOFs after the gauge), scaled by 2, K = 2: by its
// symmetry the midpoint is the equilateral triangle scaled by the r that minimizes
// E(r) = 2 A0 (Wd(r) + r^2 Wd(2 / r)) (the second step's undeformed area is r^2 A0),
// found here by golden-section search.
TEST(Extremes, SingleTriangle) {
  const Faces faces = (Faces(1, 3) << 0, 1, 2).finished();
  const Topology topology = Topology::FromFaces(faces, 3);
  Positions a(3, 3);
  a << 0, 0, 0, 1, 0, 0, 0.5, std::sqrt(0.75), 0;
  const Scene s{topology, a, 2.0 * a};
  const Material material{1.0, 1.0, 1e-2};
  InterpolationReport report;
  const Path path = Interpolate(topology, s.a, s.b, 2, material, InterpolationOptions(), &report);
  ExpectConverged(s, path, 2, material, report, 10.0, "triangle");
  const double area = std::sqrt(0.75) / 2;
  auto energy = [&](double r) {
    return 2 * area * (ScaledTriangleDensity(r, material) + r * r * ScaledTriangleDensity(2 / r, material));
  };
  double lo = 1.0, hi = 2.0;
  const double phi = (std::sqrt(5.0) - 1) / 2;
  for (int i = 0; i < 200; ++i) {
    const double x1 = hi - phi * (hi - lo), x2 = lo + phi * (hi - lo);
    (energy(x1) < energy(x2) ? hi : lo) = energy(x1) < energy(x2) ? x2 : x1;
  }
  const double r = 0.5 * (lo + hi);
  EXPECT_NEAR(report.path_energy, energy(r), 1e-12 * energy(r));
  EXPECT_LT(testing::AlignedDistance(r * a, path[1]), 1e-8);
}

// A plate with two square holes (three boundary loops), and a closed sphere: the
// geodesic converges and one extrapolation step from its first two shapes reproduces
// its third (the discrete geodesic satisfies the step's equation at s_1).
TEST(Extremes, SeveralBoundaryLoopsAndAClosedMesh) {
  const TriangleMesh plate = MakePlate(10, 10);
  // Cell (i, j) of the grid holds faces 2 (10 j + i) and 2 (10 j + i) + 1 (checked below).
  std::vector<int> removed;
  for (int cell : {2 + 10 * 2, 7 + 10 * 6}) removed.push_back(2 * cell), removed.push_back(2 * cell + 1);
  Faces holes(plate.faces.rows() - static_cast<int>(removed.size()), 3);
  for (int f = 0, row = 0; f < plate.faces.rows(); ++f)
    if (std::find(removed.begin(), removed.end(), f) == removed.end()) holes.row(row++) = plate.faces.row(f);
  const TriangleMesh holed{plate.vertices, holes};
  const TriangleMesh sphere = MakeSphere(1);
  Positions ellipsoid = sphere.vertices;
  ellipsoid.col(0) *= 1.3;
  ellipsoid.col(2) *= 0.8;
  struct Case {
    const char* name;
    Scene scene;
    size_t loops;
  };
  const Case cases[] = {{"holes", MakeScene(holed, BendPlate(plate.vertices, 0.6)), 3},
                        {"sphere", MakeScene(sphere, ellipsoid), 0}};
  const Material material{1.0, 1.0, 1e-2};
  for (const Case& c : cases) {
    const Scene& s = c.scene;
    ASSERT_EQ(s.topology.boundary_loops.size(), c.loops) << c.name;
    ASSERT_EQ(s.topology.num_components, 1) << c.name;
    InterpolationReport report;
    const Path path = Interpolate(s.topology, s.a, s.b, 4, material, InterpolationOptions(), &report);
    ExpectConverged(s, path, 4, material, report, 10.0, c.name);
    ExpectHealthyPath(s.topology, path, material, c.name);
    ExtrapolationReport step;
    const Positions next = ExtrapolateStep(s.topology, path[0], path[1], material, ExtrapolationOptions(), &step);
    ASSERT_TRUE(step.converged) << c.name << ": " << step.message;
    EXPECT_LT(testing::AlignedDistance(path[2], next), 1e-6 * Diagonal(s.b)) << c.name;
  }
}

// Two plates side by side, each deformed its own way: the gauge removes 6 DOFs per
// component, and interpolation and extrapolation give on each component what they give
// on it alone (up to a rigid motion of each component), with E the sum.
TEST(Extremes, DisconnectedMeshSolvesEachComponentAsAlone) {
  const TriangleMesh plate = MakePlate(6, 6);
  const int m = static_cast<int>(plate.vertices.rows());
  const Faces both_faces = (Faces(2 * plate.faces.rows(), 3) << plate.faces, plate.faces.array() + m).finished();
  const Positions second = plate.vertices.rowwise() + Eigen::RowVector3d(2.0, 0.0, 0.0);
  const Positions a = (Positions(2 * m, 3) << plate.vertices, second).finished();
  const Positions b1 = BendPlate(plate.vertices, 0.6), b2 = AddBump(second, 0.2, 0.5);
  const Positions b = (Positions(2 * m, 3) << b1, b2).finished();
  const Topology topology = Topology::FromFaces(both_faces, 2 * m);
  ASSERT_EQ(topology.num_components, 2);
  const Topology single = Topology::FromFaces(plate.faces, m);
  const VertexDofs dofs = ChooseVertexDofs(topology, a, {});
  EXPECT_EQ(dofs.num_dofs, 3 * 2 * m - 12);
  ASSERT_EQ(dofs.gauge_vertices.size(), 2u);
  for (int c = 0; c < 2; ++c)
    for (int v : dofs.gauge_vertices[c]) EXPECT_EQ(topology.vertex_component[v], c);

  const Material material{1.0, 1.0, 1e-2};
  InterpolationOptions options;
  options.relative_tolerance = 1e-12;
  options.absolute_tolerance = 0.0;
  InterpolationReport report, report1, report2;
  const Path path = Interpolate(topology, a, b, 4, material, options, &report);
  const Path alone1 = Interpolate(single, plate.vertices, b1, 4, material, options, &report1);
  const Path alone2 = Interpolate(single, second, b2, 4, material, options, &report2);
  ASSERT_TRUE(report.converged && report1.converged && report2.converged) << report.message;
  EXPECT_NEAR(report.path_energy, report1.path_energy + report2.path_energy, 1e-10 * report.path_energy);
  for (int k = 0; k <= 4; ++k) {
    EXPECT_LT(testing::AlignedDistance(alone1[k], path[k].topRows(m)), 1e-9) << "s_" << k;
    EXPECT_LT(testing::AlignedDistance(alone2[k], path[k].bottomRows(m)), 1e-9) << "s_" << k;
  }

  ExtrapolationOptions step_options;
  step_options.relative_tolerance = 1e-14;
  ExtrapolationReport step, step1, step2;
  const Positions next = ExtrapolateStep(topology, path[0], path[1], material, step_options, &step);
  const Positions next1 = ExtrapolateStep(single, alone1[0], alone1[1], material, step_options, &step1);
  const Positions next2 = ExtrapolateStep(single, alone2[0], alone2[1], material, step_options, &step2);
  ASSERT_TRUE(step.converged && step1.converged && step2.converged) << step.message;
  EXPECT_LT(testing::AlignedDistance(next1, next.topRows(m)), 1e-9);
  EXPECT_LT(testing::AlignedDistance(next2, next.bottomRows(m)), 1e-9);
}

}  // namespace
}  // namespace shellspace
