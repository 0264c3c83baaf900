// Accuracy presets: names, what each preset sets, and that the reference preset
// really terminates (converged, at the rounding floor) with a residual no larger than
// the default's and a path that the default approximates.
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "shellspace/accuracy.h"
#include "shellspace/names.h"
#include "shellspace/shape.h"
#include "test_util.h"

namespace shellspace {
namespace {

using testing::DataPath;

TEST(Accuracy, NamesRoundTrip) {
  for (Accuracy a : {Accuracy::kPreview, Accuracy::kDefault, Accuracy::kReference})
    EXPECT_EQ(ParseName<Accuracy>(NameOf(a), "--accuracy"), a);
  EXPECT_EQ(NameOf(Accuracy::kReference), "reference");
  EXPECT_THROW(ParseName<Accuracy>("fast", "--accuracy"), Error);
  EXPECT_THROW(ParseName<Accuracy>("", "--accuracy"), Error);
}

TEST(Accuracy, DefaultPresetIsTheStructDefaultsAndKeepsOtherFields) {
  InterpolationOptions i;
  i.relative_tolerance = 0.5;
  i.max_iterations = 3;
  i.num_threads = 1;
  i.linear_solver = NewtonLinearSolver::kCholesky;
  ApplyAccuracy(Accuracy::kDefault, &i);
  EXPECT_EQ(i.relative_tolerance, InterpolationOptions().relative_tolerance);
  EXPECT_EQ(i.absolute_tolerance, InterpolationOptions().absolute_tolerance);
  EXPECT_EQ(i.max_iterations, InterpolationOptions().max_iterations);
  EXPECT_EQ(i.num_threads, 1);
  EXPECT_EQ(i.linear_solver, NewtonLinearSolver::kCholesky);

  ExtrapolationOptions e;
  e.relative_tolerance = 0.5;
  ApplyAccuracy(Accuracy::kDefault, &e);
  EXPECT_EQ(e.relative_tolerance, ExtrapolationOptions().relative_tolerance);
  EigenmodeOptions m;
  m.tolerance = 0.5;
  ApplyAccuracy(Accuracy::kDefault, &m);
  EXPECT_EQ(m.tolerance, EigenmodeOptions().tolerance);
  TransportOptions t;
  t.interpolation.absolute_tolerance = 0.5;
  ApplyAccuracy(Accuracy::kDefault, &t);
  EXPECT_EQ(t.interpolation.absolute_tolerance, TransportOptions().interpolation.absolute_tolerance);
}

TEST(Accuracy, PresetsAreOrdered) {
  InterpolationOptions p, d, r;
  ApplyAccuracy(Accuracy::kPreview, &p);
  ApplyAccuracy(Accuracy::kDefault, &d);
  ApplyAccuracy(Accuracy::kReference, &r);
  EXPECT_GT(p.relative_tolerance, d.relative_tolerance);
  // Reference continues from the default tolerances to the rounding floor.
  EXPECT_EQ(d.relative_tolerance, r.relative_tolerance);
  EXPECT_EQ(d.absolute_tolerance, r.absolute_tolerance);
  EXPECT_FALSE(p.continue_to_rounding_floor || d.continue_to_rounding_floor);
  EXPECT_TRUE(r.continue_to_rounding_floor);
  EXPECT_GT(r.max_iterations, d.max_iterations);
  ExtrapolationOptions ep, er;
  ApplyAccuracy(Accuracy::kPreview, &ep);
  ApplyAccuracy(Accuracy::kReference, &er);
  EXPECT_GT(ep.relative_tolerance, ExtrapolationOptions().relative_tolerance);
  EXPECT_EQ(er.relative_tolerance, 0.0);
  EXPECT_EQ(er.absolute_tolerance, 0.0);
}

// The midpoint of plate -> plate_bent (K = 2) at each preset.
TEST(Accuracy, ReferenceReachesTheRoundingFloorAndBoundsTheOthers) {
  const Shape a = LoadShape(DataPath("plate.obj"));
  const Positions b = LoadCompatiblePositions(DataPath("plate_bent.obj"), a.topology);
  const Material material{1.0, 1.0, 1e-2};
  Path paths[3];
  InterpolationReport reports[3];
  const Accuracy levels[3] = {Accuracy::kPreview, Accuracy::kDefault, Accuracy::kReference};
  for (int i = 0; i < 3; ++i) {
    InterpolationOptions options;
    options.num_threads = 1;
    ApplyAccuracy(levels[i], &options);
    paths[i] = Interpolate(a.topology, a.positions, b, 2, material, options, &reports[i]);
    ASSERT_TRUE(reports[i].converged) << NameOf(levels[i]) << ": " << reports[i].message;
  }
  // Converged at the rounding floor, or where Newton's steps stall at the rounding level.
  EXPECT_TRUE(reports[2].termination == Termination::kRoundingFloor ||
              reports[2].termination == Termination::kStalled)
      << reports[2].message;
  EXPECT_LE(reports[2].el_residual, reports[1].el_residual);
  EXPECT_LE(reports[1].el_residual, reports[0].el_residual);
  // The default's midpoint and energy agree with the reference far more closely than
  // the preview's do (errors of an approximate minimizer: energy quadratic in the
  // residual, shape linear).
  const double diag = (a.positions.colwise().maxCoeff() - a.positions.colwise().minCoeff()).norm();
  const double d_default = (paths[1][1] - paths[2][1]).rowwise().norm().maxCoeff() / diag;
  const double d_preview = (paths[0][1] - paths[2][1]).rowwise().norm().maxCoeff() / diag;
  EXPECT_LT(d_default, 1e-7);
  EXPECT_LE(d_default, d_preview);
  const double e_ref = reports[2].path_energy;
  EXPECT_LT(std::abs(reports[1].path_energy - e_ref), 1e-12 * e_ref);
  EXPECT_LT(std::abs(reports[0].path_energy - e_ref), 1e-6 * e_ref);
}

// Reference continues from where default stops and keeps its best iterate, so it can
// end no less accurate, whatever rounding (BLAS threads, libm) decides past the
// tolerance; and it is reported converged at the floor or stalled there.
TEST(Accuracy, ReferenceNeverEndsAboveDefault) {
  const Shape a = LoadShape(DataPath("plate.obj"));
  const Positions b = LoadCompatiblePositions(DataPath("plate_bent.obj"), a.topology);
  for (const double eta : {1e-3, 1.0}) {
    for (const int K : {2, 4}) {
      const Material material{1.0, 1.0, eta};
      InterpolationReport reports[2];
      const Accuracy levels[2] = {Accuracy::kDefault, Accuracy::kReference};
      for (int i = 0; i < 2; ++i) {
        InterpolationOptions options;
        ApplyAccuracy(levels[i], &options);
        Interpolate(a.topology, a.positions, b, K, material, options, &reports[i]);
        ASSERT_TRUE(reports[i].converged) << NameOf(levels[i]) << ": " << reports[i].message;
      }
      EXPECT_LE(reports[1].el_residual, reports[0].el_residual) << "eta " << eta << ", K " << K;
      EXPECT_GE(reports[1].iterations, reports[0].iterations) << "eta " << eta << ", K " << K;
      EXPECT_TRUE(reports[1].termination == Termination::kRoundingFloor ||
                  reports[1].termination == Termination::kStalled)
          << reports[1].message;
    }
  }
}

// Within the rounding floor, a Newton step of loose CG that does not reduce EL ends
// the solve at the iterate before it: no step with CG forced to 1e-12 follows, which
// would cost tens of CG iterations to move EL by rounding only.
TEST(Accuracy, AFailedStepWithinTheRoundingFloorEndsTheSolve) {
  const Shape a = LoadShape(DataPath("plate.obj"));
  const Positions b = LoadCompatiblePositions(DataPath("plate_bent.obj"), a.topology);
  InterpolationOptions options;
  ApplyAccuracy(Accuracy::kReference, &options);
  std::vector<std::string> lines;
  options.progress = [&lines](const std::string& line) { lines.push_back(line); };
  InterpolationReport report;
  Interpolate(a.topology, a.positions, b, 4, Material(), options, &report);
  ASSERT_TRUE(report.converged) << report.message;
  EXPECT_EQ(report.termination, Termination::kRoundingFloor) << report.message;
  bool stopped_at_floor = false;
  for (const std::string& line : lines) {
    EXPECT_EQ(line.find("CG forced"), std::string::npos) << line;
    stopped_at_floor |= line.find("at the rounding floor, the last step") != std::string::npos;
  }
  EXPECT_TRUE(stopped_at_floor) << report.message;
  EXPECT_NE(report.message.find("the next Newton step left it at"), std::string::npos) << report.message;
  EXPECT_LE(report.el_residual, report.tolerance);
}

TEST(Accuracy, ReferenceExtrapolationConverges) {
  const Shape a = LoadShape(DataPath("hexagon.obj"));
  const Positions bump = LoadCompatiblePositions(DataPath("hexagon_bump.obj"), a.topology);
  const Positions s1 = a.positions + 0.25 * (bump - a.positions);
  const Material material{1.0, 1.0, 0.1};
  ExtrapolationOptions def, ref;
  def.num_threads = ref.num_threads = 1;
  ApplyAccuracy(Accuracy::kReference, &ref);
  ExtrapolationReport rd, rr;
  const Positions xd = ExtrapolateStep(a.topology, a.positions, s1, material, def, &rd);
  const Positions xr = ExtrapolateStep(a.topology, a.positions, s1, material, ref, &rr);
  ASSERT_TRUE(rd.converged) << rd.message;
  ASSERT_TRUE(rr.converged) << rr.message;
  EXPECT_LE(rr.residual, rr.rounding_floor * (1 + 1e-12));
  EXPECT_LE(rr.residual, rd.residual * (1 + 1e-12));
  EXPECT_LT((xd - xr).rowwise().norm().maxCoeff(), 1e-9);
}

}  // namespace
}  // namespace shellspace
