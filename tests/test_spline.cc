// Discrete splines (spline.h): key frames on one geodesic give it back, the spline beats
// the piecewise geodesic, F's gradient against finite differences of the constrained
// energy, reversal, the symmetry of a periodic spline, rigid motions, bad input.
#include <array>
#include <cmath>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/interpolation.h"
#include "shellspace/procedural.h"
#include "shellspace/spline.h"
#include "test_util.h"

namespace shellspace {
namespace {

using testing::AlignedDistance;
using testing::Perturb;
using testing::RandomRigidMotion;

const Material kMaterial{1.0, 1.0, 1e-2};

struct Plate {
  Topology topology;
  Positions flat;
};

Plate MakeSmallPlate() {
  const TriangleMesh plate = MakePlate(5, 5);
  return {Topology::FromFaces(plate.faces, plate.vertices.rows()), plate.vertices};
}

// A plate bending one way, then the other, then twisting.
std::vector<Positions> KeyFrames(const Plate& p) {
  return {p.flat, BendPlate(p.flat, 0.6), BendPlate(p.flat, -0.5, 0.2), TwistPlate(p.flat, 0.7)};
}

double MaxDistance(const Path& a, const Path& b) {
  double d = 0.0;
  for (std::size_t k = 0; k < a.size(); ++k) d = std::max(d, AlignedDistance(a[k], b[k]));
  return d;
}

TEST(Spline, KeyFramesOnOneGeodesicGiveItBack) {
  const Plate p = MakeSmallPlate();
  const Path geodesic = Interpolate(p.topology, p.flat, BendPlate(p.flat, 0.8, 0.3), 4, kMaterial);
  SplineKeyFrames keys{{geodesic[0], geodesic[2], geodesic[4]}, {0, 2, 4}};
  SplineReport report;
  const Path spline = Spline(p.topology, keys, 4, kMaterial, SplineOptions(), &report);
  EXPECT_TRUE(report.converged) << report.message;
  ASSERT_EQ(spline.size(), 5u);
  EXPECT_LT(MaxDistance(spline, geodesic), 1e-6);
  // F vanishes on a geodesic; relative to the energy of the path, only rounding is left.
  const double path_energy = 4 * ElasticEnergy(p.topology, geodesic[0], geodesic[4], kMaterial).total;
  EXPECT_LT(report.spline_energy, 1e-8 * path_energy);
}

TEST(Spline, LowerThanPiecewiseGeodesicWithKeyFramesBitForBit) {
  const Plate p = MakeSmallPlate();
  const std::vector<Positions> shapes = KeyFrames(p);
  const SplineKeyFrames keys = EvenlySpacedKeyFrames({shapes[0], shapes[1], shapes[2]}, 2);
  SplineReport report;
  const Path spline = Spline(p.topology, keys, 4, kMaterial, SplineOptions(), &report);
  EXPECT_TRUE(report.converged) << report.message;
  ASSERT_EQ(spline.size(), 5u);
  EXPECT_LT(report.spline_energy, 0.9 * report.piecewise_spline_energy);
  EXPECT_LE(report.residual, report.tolerance);
  // The Gauss-Newton outer method converges in a few iterations here.
  EXPECT_LE(report.iterations, 10);
  EXPECT_GT(report.cg_iterations, 0);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(spline[2 * i] == keys.shapes[i]) << "key frame " << i;
  ASSERT_EQ(report.dissipation.size(), 4u);
  ASSERT_EQ(report.acceleration.size(), 5u);
  EXPECT_EQ(report.acceleration[0], 0.0);
  // F is the sum of the accelerations times the time step.
  double sum = 0.0;
  for (double a : report.acceleration) sum += a / 4;
  EXPECT_NEAR(sum, report.spline_energy, 1e-9 * report.spline_energy);
  // The evaluation of F on its own agrees with the solve's.
  const double f = SplineEnergy(p.topology, spline, keys.indices, kMaterial, SplineOptions(), 1e-13);
  EXPECT_NEAR(f, report.spline_energy, 1e-6 * report.spline_energy);
}

TEST(Spline, GradientMatchesFiniteDifferencesOfTheConstrainedEnergy) {
  const Plate p = MakeSmallPlate();
  const std::vector<Positions> shapes = KeyFrames(p);
  Path path = {shapes[0], Blend(shapes[0], shapes[1], 0.5), shapes[1], Blend(shapes[1], shapes[2], 0.4), shapes[2]};
  std::mt19937 rng(7);
  path[1] = Perturb(path[1], 0.01, &rng);
  path[3] = Perturb(path[3], 0.01, &rng);
  const std::vector<int> constant = {0, 2, 4};
  for (int variant : {0, 1, 2}) {
    const bool periodic = variant == 1;
    SplineOptions options;
    options.periodic = periodic;
    if (variant == 2) {
      options.fixed.mask.assign(p.topology.num_vertices, false);
      for (int v = 0; v < 6; ++v) options.fixed.mask[v] = true;
    }
    Path shapes_here = path;
    std::vector<int> constant_here = constant;
    if (periodic) shapes_here.pop_back(), constant_here = {0, 2};
    std::vector<Positions> gradient;
    if (variant == 2)
      for (int v = 0; v < 6; ++v)
        shapes_here[1].row(v) = Blend(shapes[0], shapes[1], 0.5).row(v),
        shapes_here[3].row(v) = Blend(shapes[1], shapes[2], 0.5).row(v);
    SplineEnergy(p.topology, shapes_here, constant_here, kMaterial, options, 1e-14, &gradient);
    const double h = 1e-6;
    double max_gradient = 0.0, max_error = 0.0;
    for (const std::array<int, 3>& kvc : {std::array<int, 3>{1, 14, 2}, {1, 20, 0}, {3, 21, 1}, {3, 35, 2}}) {
      const int k = kvc[0], v = kvc[1], c = kvc[2];
      Path plus = shapes_here, minus = shapes_here;
      plus[k](v, c) += h;
      minus[k](v, c) -= h;
      const double fd = (SplineEnergy(p.topology, plus, constant_here, kMaterial, options, 1e-14) -
                         SplineEnergy(p.topology, minus, constant_here, kMaterial, options, 1e-14)) /
                        (2 * h);
      max_gradient = std::max(max_gradient, std::abs(fd));
      max_error = std::max(max_error, std::abs(fd - gradient[k](v, c)));
    }
    EXPECT_GT(max_gradient, 1e-2) << "variant " << variant;
    EXPECT_LT(max_error, 1e-5 * max_gradient) << "variant " << variant;
    for (int k : constant_here) EXPECT_EQ(gradient[k].cwiseAbs().maxCoeff(), 0.0);
  }
}

TEST(Spline, ReversedKeyFramesReverseTheSpline) {
  const Plate p = MakeSmallPlate();
  const std::vector<Positions> shapes = KeyFrames(p);
  const Path forward = Spline(p.topology, EvenlySpacedKeyFrames({shapes[0], shapes[1], shapes[3]}, 2), 4, kMaterial);
  const Path backward = Spline(p.topology, EvenlySpacedKeyFrames({shapes[3], shapes[1], shapes[0]}, 2), 4, kMaterial);
  const Path reversed(backward.rbegin(), backward.rend());
  // W is not symmetric, so neither is F: the two differ by much less than the motion.
  double motion = 0.0;
  for (std::size_t k = 1; k < forward.size(); ++k) motion = std::max(motion, AlignedDistance(forward[k], forward[k - 1]));
  EXPECT_LT(MaxDistance(forward, reversed), 2e-3 * motion);
}

Positions Mirrored(const Positions& x) {
  Positions y = x;
  y.col(2) = -y.col(2);
  return y;
}

TEST(Spline, PeriodicSplineThroughSymmetricKeyFramesIsSymmetric) {
  const Plate p = MakeSmallPlate();
  const Positions bent = BendPlate(p.flat, 0.7, 0.2);
  SplineOptions options;
  options.periodic = true;
  options.relative_tolerance = 1e-6;
  SplineReport report;
  // The mirror image maps key frame 0 to key frame 1 and F to itself: s_{k+3} = mirror(s_k).
  const Path spline =
      Spline(p.topology, EvenlySpacedKeyFrames({bent, Mirrored(bent)}, 3), 6, kMaterial, options, &report);
  EXPECT_TRUE(report.converged) << report.message;
  ASSERT_EQ(spline.size(), 6u);
  EXPECT_LT(report.spline_energy, report.piecewise_spline_energy);
  for (int k = 0; k < 3; ++k) EXPECT_LT(AlignedDistance(Mirrored(spline[k]), spline[k + 3]), 1e-6) << "k = " << k;
}

TEST(Spline, RigidMotionOfTheKeyFramesMovesTheSplineRigidly) {
  const Plate p = MakeSmallPlate();
  const std::vector<Positions> shapes = KeyFrames(p);
  // One rigid motion of all key frames: the same generator state for each.
  std::vector<Positions> moved;
  for (int i : {0, 2, 3}) {
    std::mt19937 rng(3);
    moved.push_back(RandomRigidMotion(shapes[i], &rng));
  }
  SplineOptions options;
  options.relative_tolerance = 1e-6;
  const Path a =
      Spline(p.topology, EvenlySpacedKeyFrames({shapes[0], shapes[2], shapes[3]}, 2), 4, kMaterial, options);
  const Path b = Spline(p.topology, EvenlySpacedKeyFrames(moved, 2), 4, kMaterial, options);
  EXPECT_LT(MaxDistance(a, b), 1e-6);
}

TEST(Spline, BadInputGivesOneLineErrors) {
  const Plate p = MakeSmallPlate();
  const std::vector<Positions> shapes = KeyFrames(p);
  auto message = [&](const SplineKeyFrames& keys, int K, bool periodic) {
    SplineOptions options;
    options.periodic = periodic;
    try {
      Spline(p.topology, keys, K, kMaterial, options);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  const std::string two = message(EvenlySpacedKeyFrames({shapes[0], shapes[1]}, 2), 2, false);
  EXPECT_NE(two.find("at least 3 key frames"), std::string::npos) << two;
  const std::string one = message(EvenlySpacedKeyFrames({shapes[0]}, 2), 2, true);
  EXPECT_NE(one.find("at least 2 key frames"), std::string::npos) << one;
  const std::string order = message(SplineKeyFrames{{shapes[0], shapes[1], shapes[2]}, {0, 3, 2}}, 2, false);
  EXPECT_NE(order.find("must increase"), std::string::npos) << order;
  const std::string end = message(SplineKeyFrames{{shapes[0], shapes[1], shapes[2]}, {0, 1, 3}}, 4, false);
  EXPECT_NE(end.find("end at 4"), std::string::npos) << end;
  for (const std::string& m : {two, one, order, end}) EXPECT_EQ(m.find('\n'), std::string::npos) << m;
}

TEST(Spline, FixedVerticesStayAtTheirBlends) {
  // A centred plate with a bump that rises, falls below the plane and rises again; its
  // boundary is fixed (as the faces' outer loop in the benchmark).
  Plate p = MakeSmallPlate();
  p.flat.col(0).array() -= 0.5;
  p.flat.col(1).array() -= 0.5;
  const std::vector<Positions> shapes = {AddBump(p.flat, 0.15, 0.3), AddBump(p.flat, -0.1, 0.25),
                                         AddBump(p.flat, 0.2, 0.2)};
  SplineOptions options;
  options.fixed.mask.assign(p.topology.num_vertices, false);
  for (int v = 0; v < p.topology.num_vertices; ++v)
    options.fixed.mask[v] = std::abs(std::abs(p.flat(v, 0)) - 0.5) < 1e-12 || std::abs(std::abs(p.flat(v, 1)) - 0.5) < 1e-12;
  SplineReport report;
  const Path spline = Spline(p.topology, EvenlySpacedKeyFrames(shapes, 2), 4, kMaterial, options, &report);
  EXPECT_TRUE(report.converged) << report.message;
  EXPECT_LT(report.spline_energy, report.piecewise_spline_energy);
  for (int v = 0; v < p.topology.num_vertices; ++v) {
    if (!options.fixed.mask[v]) continue;
    EXPECT_LT((spline[1].row(v) - Blend(shapes[0], shapes[1], 0.5).row(v)).norm(), 1e-14);
    EXPECT_LT((spline[3].row(v) - Blend(shapes[1], shapes[2], 0.5).row(v)).norm(), 1e-14);
  }
}

}  // namespace
}  // namespace shellspace
