// shellspace extrapolate S0 S1 --steps N: shoots a discrete geodesic from the pair
// (s_0, s_1) by N extrapolation steps and reports the energy of every step.
// Settings come from the flags or from a scene (task "extrapolate", docs/scenes.md).
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "commands/scene.h"
#include "shellspace/extrapolation.h"
#include "shellspace/path_io.h"

namespace shellspace {
namespace cli {
namespace {

// The example run without S0 and S1: s_0 = the shipped flat hexagon, s_1 a tenth of
// the way (linear blend) to the shipped bump; 9 steps then reach about the bump.
const char* kExampleS0 = "hexagon.obj";  // shipped meshes (ShippedMesh)
const char* kExampleTarget = "hexagon_bump.obj";
constexpr double kExampleFraction = 0.1;

struct ExtrapolateSettings {
  std::vector<std::string> shapes;  // S0, S1 (flags: empty runs the example)
  double first_step = 1.0;          // s_1 = s_0 + first_step (shapes[1] - s_0)
  int steps = 9;
  MaterialOptions material;
  std::string terms = "both";
  FixedSettings fixed;
  std::string fixed_motion = "hold";  // hold | linear (ExtrapolationOptions::fixed_motion)
  OutputSettings output;
  std::string solver = "quasi-newton";
  std::string accuracy = "default";  // preset applied to `defaults` (accuracy.h)
  // relative/absolute tolerance, max_iterations, num_threads, reuse_factorization,
  // levels.
  ExtrapolationOptions defaults;
  std::string where = "extrapolate";
  std::string save_scene;
};

void ReadScene(SceneReader& scene, ExtrapolateSettings* s) {
  ReadShapes(scene, &s->shapes, 2);
  scene.Number("first_step", &s->first_step, 0.0, std::numeric_limits<double>::infinity(), true);
  scene.Integer("steps", &s->steps, 1, 100000);
  ReadMaterial(scene, &s->material, &s->terms);
  ReadFixed(scene, &s->fixed);
  scene.Choice("fixed_motion", &s->fixed_motion, Names<FixedMotion>());
  SceneReader solver = scene.Object("solver");
  ReadAccuracy(solver, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->defaults); });
  solver.Choice("method", &s->solver, Names<ExtrapolationSolver>());
  solver.Bool("reuse_factorization", &s->defaults.reuse_factorization);
  solver.Number("tolerance", &s->defaults.relative_tolerance, 0.0);
  solver.Number("absolute_tolerance", &s->defaults.absolute_tolerance, 0.0);
  solver.Integer("max_iterations", &s->defaults.max_iterations, 0);
  solver.Integer("max_quasi_newton_iterations", &s->defaults.max_quasi_newton_iterations, 0);
  solver.Integer("threads", &s->defaults.num_threads, 1, 256);
  ReadLevels(solver, &s->defaults.levels);
  solver.Finish();
  ReadOutput(scene, &s->output, true);
}

nlohmann::json WriteScene(const ExtrapolateSettings& s) {
  nlohmann::json scene = {{"task", "extrapolate"}};
  WriteShapes(s.shapes, &scene);
  scene["first_step"] = s.first_step;
  scene["steps"] = s.steps;
  WriteMaterial(s.material, s.terms, &scene);
  WriteFixed(s.fixed, &scene);
  scene["fixed_motion"] = s.fixed_motion;
  scene["solver"] = {{"accuracy", s.accuracy},
                     {"method", s.solver},
                     {"reuse_factorization", s.defaults.reuse_factorization},
                     {"tolerance", s.defaults.relative_tolerance},
                     {"absolute_tolerance", s.defaults.absolute_tolerance},
                     {"max_iterations", s.defaults.max_iterations},
                     {"max_quasi_newton_iterations", s.defaults.max_quasi_newton_iterations},
                     {"threads", s.defaults.num_threads},
                     {"levels", LevelsJson(s.defaults.levels)}};
  WriteOutput(s.output, &scene);
  return scene;
}

nlohmann::json Summary(const ExtrapolateSettings& s, const InputShapes& in, const Material& material,
                       const ExtrapolationOptions& options, const ShootingReport& report,
                       const std::vector<std::string>& files) {
  return internal::ShootingSummaryJson(
      report, options, {in.topology, options.fixed.mask, material, s.terms, s.solver, s.accuracy, files});
}

int RunSettings(const ExtrapolateSettings& settings) {
  ExtrapolateSettings s = settings;
  if (s.shapes.empty()) {
    s.shapes = {ShippedMesh(kExampleS0), ShippedMesh(kExampleTarget)};
    s.first_step = kExampleFraction;
    std::cerr << "shellspace: example: s_0 = " << s.shapes[0] << ", s_1 = s_0 + " << kExampleFraction << " ("
              << s.shapes[1] << " - s_0), --steps " << s.steps << "\n";
  }
  if (s.steps < 1) throw Error("--steps must be >= 1, got " + std::to_string(s.steps));
  const Material material = EffectiveMaterial(s.material, ParseTerms(s.terms), false, s.where);
  InputShapes in = LoadInputShapes(s.shapes);
  if (s.first_step != 1.0) in.shapes[1] = in.shapes[0] + s.first_step * (in.shapes[1] - in.shapes[0]);
  ExtrapolationOptions options = s.defaults;
  options.solver = ParseName<ExtrapolationSolver>(s.solver, s.where);
  options.fixed.mask = ResolveFixedMask(s.fixed, in.topology, in.shapes[0], s.where);
  options.fixed.motion = ParseName<FixedMotion>(s.fixed_motion, s.where);
  options.progress = ProgressPrinter(s.output.quiet || s.output.json);
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  ShootingReport report;
  const Path path = Shoot(in.topology, in.shapes[0], in.shapes[1], s.steps, material, options, &report);

  std::vector<std::string> files;
  const std::string out = OutputFolder(s.output.dir, report.converged, s.output.keep_unconverged);
  if (!out.empty()) files = WritePathShapes(out, path, in.topology.faces, in.extension);
  const nlohmann::json summary = Summary(s, in, material, options, report, files);
  if (!out.empty()) WriteSummary(out, summary);
  if (s.output.json) {
    std::cout << summary.dump() << "\n";
  } else {
    std::printf("%5s %18s %18s %6s %10s %8s\n", "step", "W membrane", "W bending", "iters", "residual", "seconds");
    std::printf("%5s %18.12g %18.12g %6s %10s %8s\n", "s_1", report.initial_energy.membrane,
                report.initial_energy.bending, "-", "-", "-");
    for (const ShootingStep& step : report.steps)
    {
      std::printf("%5s %18.12g %18.12g %6d %10.3g %8.3f\n", ("s_" + std::to_string(step.shape)).c_str(),
                  step.energy.membrane, step.energy.bending, step.solve.iterations, step.solve.residual,
                  step.solve.seconds);
      for (size_t l = step.solve.levels.size(); l-- > 1;) {
        const ExtrapolationReport::Level& level = step.solve.levels[l];
        std::printf("      level %zu: %d vertices, %d iterations, residual %.3g, %.3f s\n", l, level.vertices,
                    level.iterations, level.residual, level.seconds);
      }
      if (!step.solve.levels.empty())
        std::printf("      level 0 from %s\n",
                    step.solve.prolonged_start ? "the prolonged coarse step" : ("the predictor: " + step.solve.start_fallback).c_str());
    }
    std::printf("%s, %.2f s\n", report.message.c_str(), report.seconds);
    std::printf("model: %s\n", ModelSizeLine(report.modelled, report.full).c_str());
    if (!out.empty()) std::printf("wrote %zu shapes and summary.json to %s\n", files.size(), out.c_str());
  }
  if (!report.converged)
    return ReportUnconverged("extrapolation", report.message, s.output.dir, s.output.keep_unconverged);
  return 0;
}

}  // namespace

SceneTask ExtrapolateSceneTask() { return MakeSceneTask<ExtrapolateSettings>("extrapolate"); }

void RegisterExtrapolateCommand(CLI::App* app) {
  auto s = std::make_shared<ExtrapolateSettings>();
  auto pair = std::make_shared<std::array<std::string, 2>>();
  CLI::App* command = app->add_subcommand(
      "extrapolate",
      "Shoot a discrete geodesic from (S0, S1): N extrapolation steps, each solving d2 W[s_{k-1}, s_k] + "
      "d1 W[s_k, s_{k+1}] = 0 for s_{k+1}, give s_2 .. s_{N+1}. Reports per step W[s_{k-1}, s_k] (membrane and "
      "eta * bending; the dissipation is this over tau^2), iterations, the residual max-norm and the time. "
      "Without S0 and S1: s_0 = data/hexagon.obj, s_1 = s_0 + 0.1 (data/hexagon_bump.obj - s_0), N = 9.");
  command->add_option("S0", (*pair)[0], "first shape s_0 (OBJ or PLY)");
  command->add_option("S1", (*pair)[1], "second shape s_1, same connectivity (s_1 - s_0 is the first step)");
  command->add_option("--steps,-N", s->steps, "number of extrapolation steps N (writes s_0 .. s_{N+1})")
      ->capture_default_str();
  s->material.AddTo(command);
  AddAccuracyFlag(command, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->defaults); });
  AddTermsFlag(command, &s->terms);
  AddFixedFlags(command, &s->fixed,
                "file of zero-based vertex indices that keep their position of s_1 in every later shape");
  AddOutputFlags(command, &s->output, "write DIR/shape_00.EXT .. shape_{N+1}.EXT (format of S0) and DIR/summary.json",
                 "per-step",
                 ": steps [{shape, membrane, bending, total, iterations, residual, seconds, ...}], initial {membrane, "
                 "bending, total}, converged, ...");
  AddChoice<FixedMotion>(command, "--fixed-motion", &s->fixed_motion,
      "hold: fixed vertices keep their position of s_k in s_{k+1}; linear: they continue linearly "
      "(2 s_k - s_{k-1}), as interpolation moves them");
  AddChoice<ExtrapolationSolver>(command, "--solver", &s->solver,
      "quasi-newton: Anderson-accelerated iteration on one Cholesky of the metric at s_k (fastest, "
      "Newton fallback); lu: Newton with UMFPACK's sparse LU of the reduced Jacobian; ceres: the "
      "least-squares formulation solved by Ceres (Gauss-Newton on the normal equations, slowest)");
  command->add_flag("--reuse-factorization", s->defaults.reuse_factorization,
                    "lu: keep the LU while that is cheaper (chord steps; linear convergence, fewer factorizations)");
  command->add_option("--tolerance", s->defaults.relative_tolerance,
                      "stop at |F|_inf <= max(this x |F(predictor)|_inf, absolute tolerance, rounding floor)")
      ->capture_default_str();
  command->add_option("--absolute-tolerance", s->defaults.absolute_tolerance, "in F's units (mu * length)")
      ->capture_default_str();
  command->add_option("--max-iterations", s->defaults.max_iterations, "Newton or Ceres iterations per step")
      ->capture_default_str();
  command->add_option("--max-quasi-newton-iterations", s->defaults.max_quasi_newton_iterations,
                      "quasi-newton: iterations per step before it hands over to Newton")
      ->capture_default_str();
  command->add_option("--threads", s->defaults.num_threads, "threads for the element evaluation and Ceres")
      ->capture_default_str();
  AddLevelsFlag(command, &s->defaults.levels,
                "1 (the coarse start measures slower than the predictor; ExtrapolationOptions::levels)");
  command->add_option("--save-scene", s->save_scene, "write these settings as a scene file (docs/scenes.md), then run");
  command->callback([s, pair]() {
    if ((*pair)[0].empty() != (*pair)[1].empty())
      throw Error("give both S0 and S1, or neither (to run the shipped example)");
    if (!(*pair)[0].empty()) s->shapes = {(*pair)[0], (*pair)[1]};
    const int code = RunSettings(*s);
    if (code != 0) throw CommandFailed{code};
  });
}

}  // namespace cli
}  // namespace shellspace
