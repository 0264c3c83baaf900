// Prolongation between the levels of a mesh hierarchy and multiresolution
// interpolation and extrapolation (src/multires/, calculus/extrapolation.cc), on
// hierarchies made by midpoint subdivision.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "multires/multires_interpolation.h"
#include "multires/prolongation.h"
#include "shellspace/extrapolation.h"
#include "shellspace/interpolation.h"
#include "shellspace/procedural.h"
#include "shellspace/shape.h"
#include "shellspace/subdivision.h"
#include "shellspace/vertex_selection.h"
#include "test_util.h"

namespace shellspace {
namespace {

using internal::DetailTransfer;
using internal::Prolongation;

// The level that `fine` (a subdivision of `coarse`) was made from: SubdivideMidpoint
// keeps the coarse vertices' indices, so coarse vertex i is fine vertex i.
MeshLevel SubdivisionLevel(const Topology& coarse, const std::vector<Positions>& fine_shapes,
                           const FixedVertices& fine_fixed) {
  MeshLevel level;
  level.topology = coarse;
  const int n = coarse.num_vertices;
  for (int i = 0; i < n; ++i) level.fine_vertex.push_back(i);
  for (const Positions& shape : fine_shapes) level.shapes.push_back(shape.topRows(n));
  if (!fine_fixed.mask.empty()) level.fixed.mask.assign(fine_fixed.mask.begin(), fine_fixed.mask.begin() + n);
  level.from_subdivision = true;
  return level;
}

MeshLevel InputLevel(const Topology& topology, const std::vector<Positions>& shapes, const FixedVertices& fixed) {
  MeshLevel level;
  level.topology = topology;
  for (int i = 0; i < topology.num_vertices; ++i) level.fine_vertex.push_back(i);
  level.shapes = shapes;
  level.fixed = fixed;
  return level;
}

struct PlatePair {
  Topology coarse, fine;
  Positions a, b;  // on the fine mesh
};

// A flat plate subdivided `rounds` times and the same plate bent (the bend applied to
// the fine plate, so that B is not a subdivided shape: it has detail).
PlatePair MakePlatePair(int cells, int rounds) {
  const TriangleMesh plate = MakePlate(cells, cells);
  PlatePair pair;
  pair.coarse = Topology::FromFaces(plate.faces, plate.vertices.rows());
  const SubdividedShapes fine = SubdivideMidpoint(pair.coarse, {plate.vertices}, rounds);
  pair.fine = fine.topology;
  pair.a = fine.shapes[0];
  pair.b = BendPlate(pair.a, M_PI / 2, M_PI / 6);
  return pair;
}

double MaxDifference(const Positions& x, const Positions& y) { return (x - y).cwiseAbs().maxCoeff(); }

TEST(Prolongation, ReproducesAnExactSubdivisionLevel) {
  // Coarse shapes of a path, subdivided: prolonging the coarse ones is the subdivision.
  const TriangleMesh plate = MakePlate(5, 4);
  const Topology coarse = Topology::FromFaces(plate.faces, plate.vertices.rows());
  std::mt19937 rng(7);
  const Positions a = plate.vertices, b = BendPlate(plate.vertices, 1.2, 0.4);
  const Path coarse_path = {a, testing::Perturb(Blend(a, b, 0.5), 0.02, &rng), b};
  const SubdividedShapes fine = SubdivideMidpoint(coarse, coarse_path, 1);
  const MeshLevel level = SubdivisionLevel(coarse, {fine.shapes[0], fine.shapes[2]}, {});
  const Prolongation prolongation(fine.topology, level, fine.shapes[0]);
  for (DetailTransfer transfer : {DetailTransfer::kNone, DetailTransfer::kGlobal, DetailTransfer::kLocalFrames}) {
    const Path prolonged = internal::ProlongPath(prolongation, coarse_path, fine.shapes[0], fine.shapes[2], transfer);
    ASSERT_EQ(prolonged.size(), 3u);
    for (int k = 0; k < 3; ++k) EXPECT_LT(MaxDifference(prolonged[k], fine.shapes[k]), 1e-14) << k;
  }
}

TEST(Prolongation, EndShapesKeepTheirDetail) {
  // A shape that is not subdivided (the plate bent after subdivision) is its own
  // restriction prolonged with its own detail, with either base.
  const PlatePair pair = MakePlatePair(4, 1);
  for (bool from_subdivision : {true, false}) {
    MeshLevel level = SubdivisionLevel(pair.coarse, {pair.a, pair.b}, {});
    level.from_subdivision = from_subdivision;
    const Prolongation prolongation(pair.fine, level, pair.a);
    for (const Positions* shape : {&pair.a, &pair.b}) {
      for (DetailTransfer transfer : {DetailTransfer::kGlobal, DetailTransfer::kLocalFrames}) {
        const Positions back =
            prolongation.Prolong(prolongation.Restrict(*shape), prolongation.Detail(*shape, transfer), transfer);
        EXPECT_LT(MaxDifference(back, *shape), 1e-13) << from_subdivision;
      }
      EXPECT_GT(MaxDifference(prolongation.Extend(prolongation.Restrict(pair.b)), pair.b), 1e-4);
    }
  }
}

TEST(Prolongation, HarmonicExtensionIsAffineAndDetailTurnsWithTheSurface) {
  const PlatePair pair = MakePlatePair(4, 1);
  MeshLevel level = SubdivisionLevel(pair.coarse, {pair.a, pair.b}, {});
  level.from_subdivision = false;  // the harmonic extension on the same nesting
  const Prolongation prolongation(pair.fine, level, pair.a);
  std::mt19937 rng(3);
  const Positions coarse = prolongation.Restrict(pair.b);
  const Positions moved = testing::RandomRigidMotion(coarse, &rng);
  // The rigid motion from coarse to moved, by three non-collinear vertices' frames.
  const Eigen::Vector3d origin = coarse.row(0), moved_origin = moved.row(0);
  Eigen::Matrix3d from, to;
  from << (coarse.row(1) - coarse.row(0)).transpose(), (coarse.row(7) - coarse.row(0)).transpose(),
      (coarse.row(12) - coarse.row(0)).transpose();
  to << (moved.row(1) - moved.row(0)).transpose(), (moved.row(7) - moved.row(0)).transpose(),
      (moved.row(12) - moved.row(0)).transpose();
  const Eigen::Matrix3d rotation = to * from.inverse();
  const Positions detail = prolongation.Detail(pair.b, DetailTransfer::kLocalFrames);
  const Positions here = prolongation.Prolong(coarse, detail, DetailTransfer::kLocalFrames);
  const Positions there = prolongation.Prolong(moved, detail, DetailTransfer::kLocalFrames);
  Positions expected = (here.rowwise() - origin.transpose()) * rotation.transpose();
  expected.rowwise() += moved_origin.transpose();
  EXPECT_LT(MaxDifference(there, expected), 1e-12);
  // Global detail does not turn with it.
  const Positions global = prolongation.Prolong(moved, prolongation.Detail(pair.b, DetailTransfer::kGlobal),
                                                DetailTransfer::kGlobal);
  EXPECT_GT(MaxDifference(global, expected), 1e-5);
}

TEST(Prolongation, SubdivisionLevelNeedsTwoParentsPerRemovedVertex) {
  const PlatePair pair = MakePlatePair(3, 1);
  MeshLevel level = SubdivisionLevel(pair.coarse, {pair.a, pair.b}, {});
  std::swap(level.fine_vertex[0], level.fine_vertex[1]);
  level.fine_vertex[0] = pair.coarse.num_vertices;  // a midpoint kept instead of vertex 0
  EXPECT_NE(testing::ErrorOf([&] { Prolongation(pair.fine, level, pair.a); }).find("coarse vertices"),
            std::string::npos);
}

struct Solved {
  Path path;
  InterpolationReport report;
};

Solved SolveSingle(const PlatePair& pair, int K, const InterpolationOptions& options) {
  Solved s;
  InterpolationOptions single = options;
  single.levels = 1;
  s.path = Interpolate(pair.fine, pair.a, pair.b, K, Material(), single, &s.report);
  return s;
}

Solved SolveMultires(const PlatePair& pair, int K, const InterpolationOptions& options) {
  MeshHierarchy hierarchy;
  hierarchy.levels.push_back(InputLevel(pair.fine, {pair.a, pair.b}, options.fixed));
  hierarchy.levels.push_back(SubdivisionLevel(pair.coarse, {pair.a, pair.b}, options.fixed));
  Solved s;
  s.path = internal::InterpolateOnHierarchy(hierarchy, K, Material(), options, &s.report);
  return s;
}

// Multiresolution and single-level solves both meet the fine problem's stopping rule,
// and their paths differ by what that rule allows: for each, the distance to the exact
// geodesic is about |H^{-1}| EL, and EL <= tolerance = 1e-10 EL(linear blend) (here
// about 1e-10 in absolute terms, the inner shapes' coordinates of order 1); the
// bound asserted, 1e-6 after the best rigid alignment of each inner shape, leaves
// |H^{-1}| up to 1e4.
void ExpectSameGeodesic(const PlatePair& pair, int K, const InterpolationOptions& options) {
  const Solved single = SolveSingle(pair, K, options);
  const Solved multi = SolveMultires(pair, K, options);
  ASSERT_TRUE(single.report.converged) << single.report.message;
  ASSERT_TRUE(multi.report.converged) << multi.report.message;
  EXPECT_LE(multi.report.el_residual, multi.report.tolerance);
  EXPECT_LE(single.report.el_residual, single.report.tolerance);
  EXPECT_NEAR(multi.report.tolerance, single.report.tolerance, 1e-3 * single.report.tolerance);
  ASSERT_EQ(multi.report.levels.size(), 2u);
  EXPECT_EQ(multi.report.levels[0].vertices, pair.fine.num_vertices);
  EXPECT_EQ(multi.report.levels[1].vertices, pair.coarse.num_vertices);
  EXPECT_TRUE(multi.report.levels[1].converged);
  EXPECT_EQ(multi.report.iterations, multi.report.levels[0].iterations);
  ASSERT_EQ(multi.path.size(), single.path.size());
  for (int k = 1; k < K; ++k) {
    const double d = options.fixed.mask.empty() ? testing::AlignedDistance(single.path[k], multi.path[k])
                                                : MaxDifference(single.path[k], multi.path[k]);
    EXPECT_LT(d, 1e-6) << "shape " << k;
  }
  EXPECT_NEAR(multi.report.path_energy, single.report.path_energy, 1e-9 * single.report.path_energy);
}

TEST(MultiresInterpolation, EqualsSingleLevelK2) { ExpectSameGeodesic(MakePlatePair(6, 1), 2, {}); }

TEST(MultiresInterpolation, EqualsSingleLevelK4) { ExpectSameGeodesic(MakePlatePair(6, 1), 4, {}); }

TEST(MultiresInterpolation, FixedVerticesAtTheirBlendOnEveryLevel) {
  const PlatePair pair = MakePlatePair(6, 1);
  InterpolationOptions options;
  options.fixed.mask = VertexMask(BoundaryVertices(pair.fine, 0), pair.fine.num_vertices);
  ExpectSameGeodesic(pair, 4, options);
  const Solved multi = SolveMultires(pair, 4, options);
  for (int k = 1; k < 4; ++k)
    for (int v = 0; v < pair.fine.num_vertices; ++v)
      if (options.fixed.mask[v])
        EXPECT_LT((multi.path[k].row(v) - Blend(pair.a, pair.b, k / 4.0).row(v)).norm(), 1e-15);
}

// Through the public API, with the hierarchy BuildMeshHierarchy makes: decimated
// where B is bent after subdivision, the exact subdivision level where both shapes are
// subdivided.
TEST(MultiresInterpolation, BuiltHierarchyGivesTheSingleLevelGeodesic) {
  const PlatePair bent_after = MakePlatePair(12, 1);
  const TriangleMesh plate = MakePlate(12, 12);
  const Topology coarse = Topology::FromFaces(plate.faces, plate.vertices.rows());
  const SubdividedShapes subdivided =
      SubdivideMidpoint(coarse, {plate.vertices, BendPlate(plate.vertices, M_PI / 2, M_PI / 6)}, 1);
  const PlatePair bent_before{coarse, subdivided.topology, subdivided.shapes[0], subdivided.shapes[1]};
  for (const PlatePair* pair : {&bent_after, &bent_before}) {
    InterpolationOptions options;
    options.levels = 1;
    InterpolationReport single, multi;
    const Path one = Interpolate(pair->fine, pair->a, pair->b, 2, Material(), options, &single);
    options.levels = 2;
    const Path two = Interpolate(pair->fine, pair->a, pair->b, 2, Material(), options, &multi);
    ASSERT_TRUE(single.converged && multi.converged) << multi.message;
    ASSERT_EQ(multi.levels.size(), 2u);
    EXPECT_LT(multi.levels[1].vertices, pair->fine.num_vertices);
    EXPECT_LE(multi.el_residual, multi.tolerance);
    EXPECT_LT(testing::AlignedDistance(one[1], two[1]), 1e-6);
    EXPECT_NEAR(multi.path_energy, single.path_energy, 1e-9 * single.path_energy);
  }
}

TEST(MultiresInterpolation, BadLevelsAreRejected) {
  const PlatePair pair = MakePlatePair(3, 1);
  InterpolationOptions options;
  options.levels = 0;
  EXPECT_NE(testing::ErrorOf([&] { Interpolate(pair.fine, pair.a, pair.b, 2, Material(), options); }).find("levels"),
            std::string::npos);
}

TEST(MultiresInterpolation, AutomaticLevels) {
  EXPECT_EQ(AutomaticLevels(441), 1);
  EXPECT_EQ(AutomaticLevels(InterpolationOptions::kMultiresolutionMinVertices - 1), 1);
  EXPECT_EQ(AutomaticLevels(InterpolationOptions::kMultiresolutionMinVertices), 2);
  EXPECT_EQ(AutomaticLevels(114000), 3);
}


// A multiresolution shot: every step's root satisfies the fine step's equation to the
// fine stopping rule (|F|_inf at the returned shapes, evaluated afresh, below the
// tolerance, which is the single-level shot's: 1e-12 |F(predictor)|_inf or the
// rounding floor) and, the start moved onto the predictor's gauge, is the single-level
// shot's shape (the roots differ by what the rule allows: |M^{-1}| times the
// tolerance; the bound 1e-7 leaves |M^{-1}| up to ~1e4 here). Returns the
// multiresolution shot's report.
ShootingReport ExpectSameShot(const Topology& topology, const Positions& s0, const Positions& s1, int levels,
                              const Material& material, const FixedVertices& fixed = {}) {
  ExtrapolationOptions options;
  options.fixed = fixed;
  options.levels = 1;
  ShootingReport single_report, multi_report;
  const Path single = Shoot(topology, s0, s1, 3, material, options, &single_report);
  options.levels = levels;
  const Path multi = Shoot(topology, s0, s1, 3, material, options, &multi_report);
  EXPECT_TRUE(single_report.converged) << single_report.message;
  EXPECT_TRUE(multi_report.converged) << multi_report.message;
  if (multi.size() != single.size() || !multi_report.converged) {
    ADD_FAILURE() << "shots of different lengths";
    return multi_report;
  }
  EXPECT_GT(multi_report.steps[0].solve.seconds_hierarchy, 0.0);
  for (std::size_t k = 2; k < multi.size(); ++k) {
    SCOPED_TRACE("s_" + std::to_string(k));
    const ExtrapolationReport& step = multi_report.steps[k - 2].solve;
    const ExtrapolationReport& alone = single_report.steps[k - 2].solve;
    EXPECT_TRUE(alone.levels.empty());
    EXPECT_EQ(static_cast<int>(step.levels.size()), levels);
    if (static_cast<int>(step.levels.size()) != levels) continue;
    for (int l = 1; l < levels; ++l) {
      EXPECT_TRUE(step.levels[l].converged);
      EXPECT_LT(step.levels[l].vertices, step.levels[l - 1].vertices);
    }
    EXPECT_EQ(step.levels[0].vertices, topology.num_vertices);
    EXPECT_EQ(step.levels[0].iterations, step.iterations);
    EXPECT_EQ(step.prolonged_start, step.start_fallback.empty());
    EXPECT_EQ(step.prolonged_start, step.start_residual < step.initial_residual);
    EXPECT_NEAR(step.initial_residual, alone.initial_residual, 1e-6 * alone.initial_residual);
    const ExtrapolationSystem system =
        EvaluateExtrapolationSystem(topology, multi[k - 2], multi[k - 1], multi[k], material, false);
    double residual = 0.0;  // over the free vertices' equations (fixed ones have reactions)
    for (int v = 0; v < topology.num_vertices; ++v)
      if (!fixed.IsFixed(v)) residual = std::max(residual, system.residual.segment<3>(3 * v).lpNorm<Eigen::Infinity>());
    EXPECT_LE(residual, step.tolerance);
    for (int v = 0; v < topology.num_vertices; ++v)
      if (fixed.IsFixed(v)) EXPECT_TRUE(multi[k].row(v) == single[k].row(v)) << "fixed vertex " << v;
    EXPECT_LE(step.tolerance, std::max(1e-12 * alone.initial_residual, alone.rounding_floor) * 1.01);
    EXPECT_LT(MaxDifference(multi[k], single[k]), 1e-7);
  }
  return multi_report;
}

// The shipped cylinder subdivided once (2112 vertices) and a tenth of its twist: the
// exact subdivision level (544 vertices) below it; the prolonged start has a smaller
// residual than the predictor, and the fine solve starts there.
TEST(MultiresExtrapolation, ShotFromTheProlongedStartEqualsSingleLevel) {
  const Shape cylinder = LoadShape(testing::DataPath("cylinder.obj"));
  const Positions twisted = LoadCompatiblePositions(testing::DataPath("cylinder_twisted.obj"), cylinder.topology);
  const SubdividedShapes fine = SubdivideMidpoint(cylinder.topology, {cylinder.positions, twisted}, 1);
  const Positions s1 = fine.shapes[0] + 0.1 * (fine.shapes[1] - fine.shapes[0]);
  const ShootingReport report = ExpectSameShot(fine.topology, fine.shapes[0], s1, 2, Material{1.0, 1.0, 1e-3});
  for (const ShootingStep& step : report.steps) {
    EXPECT_TRUE(step.solve.prolonged_start) << "s_" << step.shape << ": " << step.solve.start_fallback;
    ASSERT_EQ(step.solve.levels.size(), 2u);
    EXPECT_EQ(step.solve.levels[1].vertices, cylinder.topology.num_vertices);
  }
}

// A plate subdivided twice, both shapes subdivided: the two exact subdivision levels.
TEST(MultiresExtrapolation, ShotOnThreeSubdivisionLevelsEqualsSingleLevel) {
  const TriangleMesh plate = MakePlate(10, 10);
  const Topology coarse = Topology::FromFaces(plate.faces, plate.vertices.rows());
  const SubdividedShapes fine = SubdivideMidpoint(coarse, {plate.vertices, BendPlate(plate.vertices, 0.3, 0.1)}, 2);
  const ShootingReport report = ExpectSameShot(fine.topology, fine.shapes[0], fine.shapes[1], 3, Material{1.0, 1.0, 1e-2});
  for (const ShootingStep& step : report.steps)
    if (step.solve.levels.size() == 3u) EXPECT_EQ(step.solve.levels[2].vertices, coarse.num_vertices);
  // The boundary fixed, moving linearly: every level moves its surviving part so, the
  // fine start puts the fixed vertices where the predictor has them.
  SCOPED_TRACE("boundary fixed");
  const FixedVertices linear{VertexMask(BoundaryVertices(fine.topology, 0), fine.topology.num_vertices),
                             FixedMotion::kLinear};
  ExpectSameShot(fine.topology, fine.shapes[0], fine.shapes[1], 3, Material{1.0, 1.0, 1e-2}, linear);
}

// A plate subdivided and then bent a little: decimated coarse level, whose prolonged
// start has a larger residual than the predictor's (the extension adds membrane
// strain the thin plate resists). Every step falls back to the predictor and says so,
// and the shot is the single-level one bit for bit.
TEST(MultiresExtrapolation, WorseProlongedStartFallsBackToThePredictor) {
  const PlatePair pair = MakePlatePair(12, 1);
  const Positions s1 = BendPlate(pair.a, 0.3, 0.1);
  const Material material{1.0, 1.0, 1e-2};
  const ShootingReport report = ExpectSameShot(pair.fine, pair.a, s1, 2, material);
  for (const ShootingStep& step : report.steps) {
    EXPECT_FALSE(step.solve.prolonged_start);
    EXPECT_NE(step.solve.start_fallback.find("is not below the predictor's"), std::string::npos)
        << step.solve.start_fallback;
  }
  ExtrapolationOptions options;
  options.levels = 1;
  const Path single = Shoot(pair.fine, pair.a, s1, 3, material, options);
  options.levels = 2;
  const Path multi = Shoot(pair.fine, pair.a, s1, 3, material, options);
  ASSERT_EQ(multi.size(), single.size());
  for (std::size_t k = 0; k < single.size(); ++k) EXPECT_TRUE(multi[k] == single[k]) << "s_" << k;
}

// levels = 1 is the single-level step, and so is automatic, bit for bit; a hierarchy
// that cannot have a second level (too few vertices) is one too.
TEST(MultiresExtrapolation, OneLevelIsTheSingleLevelStep) {
  const PlatePair pair = MakePlatePair(6, 1);
  const Positions s1 = BendPlate(pair.a, 0.3, 0.1);
  ExtrapolationOptions options;
  options.levels = 1;
  ShootingReport one_report, other_report;
  const Path one = Shoot(pair.fine, pair.a, s1, 2, Material(), options, &one_report);
  for (const int levels : {InterpolationOptions::kAutomaticLevels, 2}) {
    options.levels = levels;
    const Path other = Shoot(pair.fine, pair.a, s1, 2, Material(), options, &other_report);
    ASSERT_EQ(other.size(), one.size());
    for (std::size_t k = 0; k < one.size(); ++k) EXPECT_TRUE(other[k] == one[k]) << "levels " << levels;
    EXPECT_TRUE(other_report.steps[0].solve.levels.empty());
  }
  options.levels = 0;
  EXPECT_NE(testing::ErrorOf([&] { Shoot(pair.fine, pair.a, s1, 2, Material(), options); }).find("levels"),
            std::string::npos);
}

}  // namespace
}  // namespace shellspace
