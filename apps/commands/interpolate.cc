// shellspace interpolate A B --steps K: the discrete geodesic from A to B.
// Settings come from the flags or from a scene (task "interpolate", docs/scenes.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include "commands/commands.h"
#include "commands/scene.h"
#include "shellspace/interpolation.h"
#include "shellspace/path_io.h"

namespace shellspace {
namespace cli {
namespace {

// The example run without A and B: shipped meshes.
const char* kExampleA = "plate.obj";  // shipped meshes (ShippedMesh)
const char* kExampleB = "plate_bent.obj";

struct InterpolateSettings {
  std::vector<std::string> shapes;  // A, B (flags: empty runs the example)
  int steps = 4;
  MaterialOptions material;
  std::string terms = "both";
  FixedSettings fixed;
  OutputSettings output;
  std::string solver = "newton", hessian = "hand", linear_solver = "pcg", ordering = "auto", init = "linear";
  bool coarse_to_fine = true;
  std::string accuracy = "default";  // preset applied to `defaults` (accuracy.h)
  // continuation_levels, tolerances, max_iterations, num_threads, reduce_model.
  InterpolationOptions defaults;
  std::string where = "interpolate";  // names the source in errors
  std::string save_scene;             // flags only: write these settings as a scene first
};

void ReadScene(SceneReader& scene, InterpolateSettings* s) {
  s->where = "interpolate";
  ReadShapes(scene, &s->shapes, 2);
  scene.Integer("steps", &s->steps, 1, 100000);
  ReadMaterial(scene, &s->material, &s->terms);
  ReadFixed(scene, &s->fixed);
  SceneReader solver = scene.Object("solver");
  ReadAccuracy(solver, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->defaults); });
  solver.Choice("method", &s->solver, Names<InterpolationSolver>());
  solver.Choice("hessian", &s->hessian, Names<HessianSource>());
  solver.Choice("linear_solver", &s->linear_solver, Names<NewtonLinearSolver>());
  solver.Choice("ordering", &s->ordering, Names<FillOrdering>());
  solver.Choice("init", &s->init, Names<InitialPath>());
  solver.Bool("coarse_to_fine", &s->coarse_to_fine);
  solver.Integer("continuation", &s->defaults.continuation_levels, -1, 12);
  ReadLevels(solver, &s->defaults.levels);
  ReadTolerances(solver, &s->defaults);
  solver.Number("time_limit", &s->defaults.time_limit_seconds, 0.0);
  solver.Integer("threads", &s->defaults.num_threads, 1, 256);
  solver.Bool("reduce_model", &s->defaults.reduce_model);
  solver.Finish();
  ReadOutput(scene, &s->output, true);
}

nlohmann::json WriteScene(const InterpolateSettings& s) {
  nlohmann::json scene = {{"task", "interpolate"}};
  WriteShapes(s.shapes, &scene);
  scene["steps"] = s.steps;
  WriteMaterial(s.material, s.terms, &scene);
  WriteFixed(s.fixed, &scene);
  scene["solver"] = {{"accuracy", s.accuracy},
                     {"method", s.solver},
                     {"hessian", s.hessian},
                     {"linear_solver", s.linear_solver},
                     {"ordering", s.ordering},
                     {"init", s.init},
                     {"coarse_to_fine", s.coarse_to_fine},
                     {"continuation", s.defaults.continuation_levels},
                     {"levels", LevelsJson(s.defaults.levels)},
                     {"tolerance", s.defaults.relative_tolerance},
                     {"absolute_tolerance", s.defaults.absolute_tolerance},
                     {"max_iterations", s.defaults.max_iterations},
                     {"time_limit", s.defaults.time_limit_seconds},
                     {"threads", s.defaults.num_threads},
                     {"reduce_model", s.defaults.reduce_model}};
  WriteOutput(s.output, &scene);
  return scene;
}

nlohmann::json Summary(const InterpolateSettings& s, const InputShapes& in, const Material& material,
                       const InterpolationOptions& options, const InterpolationReport& report,
                       const std::vector<std::string>& files) {
  return internal::InterpolationSummaryJson(
      s.steps, report, {in.topology, options.fixed.mask, material, s.terms, s.solver, s.accuracy, files});
}

int RunSettings(const InterpolateSettings& settings) {
  InterpolateSettings s = settings;
  if (s.shapes.empty()) {
    s.shapes = {ShippedMesh(kExampleA), ShippedMesh(kExampleB)};
    std::cerr << "shellspace: example: interpolate " << s.shapes[0] << " " << s.shapes[1] << " --steps " << s.steps
              << "\n";
  }
  if (s.steps < 1) throw Error("--steps must be >= 1, got " + std::to_string(s.steps));
  const Material material = EffectiveMaterial(s.material, ParseTerms(s.terms), false, s.where);
  const InputShapes in = LoadInputShapes(s.shapes);
  InterpolationOptions options = s.defaults;
  options.fixed.mask = ResolveFixedMask(s.fixed, in.topology, in.shapes[0], s.where);
  // (The names were checked by CLI11 or the scene reader.)
  options.solver = ParseName<InterpolationSolver>(s.solver, s.where);
  options.hessian = ParseName<HessianSource>(s.hessian, s.where);
  options.linear_solver = ParseName<NewtonLinearSolver>(s.linear_solver, s.where);
  options.ordering = ParseName<FillOrdering>(s.ordering, s.where);
  options.initial_path = ParseName<InitialPath>(s.init, s.where);
  options.coarse_to_fine = s.coarse_to_fine;
  options.progress = ProgressPrinter(s.output.quiet || s.output.json);
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  InterpolationReport report;
  const Path path = Interpolate(in.topology, in.shapes[0], in.shapes[1], s.steps, material, options, &report);
  std::vector<std::string> files;
  const std::string out = OutputFolder(s.output.dir, report.converged, s.output.keep_unconverged);
  if (!out.empty()) files = WritePathShapes(out, path, in.topology.faces, in.extension);
  const nlohmann::json summary = Summary(s, in, material, options, report, files);
  if (!out.empty()) WriteSummary(out, summary);
  if (s.output.json) {
    std::cout << summary.dump() << "\n";
  } else {
    std::printf("path energy %.12g, length %.12g, %d iterations, EL residual %.3g, %.2f s\n", report.path_energy,
                report.length, report.iterations, report.el_residual, report.seconds);
    std::printf("%s\n", report.message.c_str());
    std::printf("step  dissipation K^2 W: membrane          bending            total\n");
    for (size_t k = 0; k < report.steps.size(); ++k) {
      const double K2 = double(s.steps) * s.steps;
      std::printf("%4zu  %24.12g %18.12g %18.12g\n", k + 1, K2 * report.steps[k].membrane, K2 * report.steps[k].bending,
                  K2 * report.steps[k].total);
    }
    for (size_t l = report.levels.size(); l-- > 0;) {
      const InterpolationReport::Level& level = report.levels[l];
      std::printf("level %zu: %d vertices, %d iterations (+%d coarse), EL residual %.3g -> %.3g, %.2f s\n", l,
                  level.vertices, level.iterations, level.coarse_iterations, level.initial_el_residual,
                  level.el_residual, level.seconds);
    }
    if (options.reduce_model && report.modelled.variables < report.full.variables)
      std::printf("model: %s\n", ModelSizeLine(report.modelled, report.full).c_str());
    if (!out.empty()) std::printf("wrote %zu shapes and summary.json to %s\n", files.size(), out.c_str());
  }
  if (!report.converged)
    return ReportUnconverged("interpolation", report.message, s.output.dir, s.output.keep_unconverged);
  return 0;
}

}  // namespace

SceneTask InterpolateSceneTask() { return MakeSceneTask<InterpolateSettings>("interpolate"); }

void RegisterInterpolateCommand(CLI::App* app) {
  auto s = std::make_shared<InterpolateSettings>();
  auto ab = std::make_shared<std::array<std::string, 2>>();
  CLI::App* command = app->add_subcommand(
      "interpolate",
      "Discrete geodesic from A to B: minimizes K sum_k W[s_{k-1}, s_k] over the K - 1 inner shapes. Without A "
      "and B: data/plate.obj to data/plate_bent.obj.");
  command->add_option("A", (*ab)[0], "start shape s_0 (OBJ or PLY)");
  command->add_option("B", (*ab)[1], "end shape s_K, same connectivity");
  command->add_option("--steps,-K", s->steps, "number of steps K (K + 1 shapes)")->capture_default_str();
  s->material.AddTo(command);
  AddAccuracyFlag(command, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->defaults); });
  AddTermsFlag(command, &s->terms);
  AddFixedFlags(command, &s->fixed,
                "file of zero-based vertex indices held in every shape at their linear blend of A and B");
  AddOutputFlags(command, &s->output, "write DIR/shape_00.EXT .. shape_K.EXT and DIR/summary.json", "per-iteration");
  AddChoice<InterpolationSolver>(command, "--solver", &s->solver,
      "newton (exact Newton) or ceres (trust region, Gauss-Newton)");
  AddChoice<HessianSource>(command, "--hessian", &s->hessian,
      "Newton's Hessian: hand (hand-derived) or autodiff (nested Jets)");
  AddChoice<NewtonLinearSolver>(command, "--linear-solver", &s->linear_solver,
      "Newton's linear solver: pcg (CG, per-shape Cholesky preconditioner) or cholesky");
  AddChoice<FillOrdering>(command, "--ordering", &s->ordering, "fill-reducing ordering: auto, amd, metis, nesdis");
  AddChoice<InitialPath>(command, "--init", &s->init, "initial path: linear (blend), paper (A..A,B + Gauss-Seidel), elastic (elastic averages of A and B; automatic for eta / edge^2 > 10) or rigid (rotations and stretches of the triangles blended; automatic where the linear blend collapses a triangle)");
  command->add_flag_callback("--no-coarse-to-fine", [s]() { s->coarse_to_fine = false; },
                             "do not solve with K/2 steps first");
  command->add_option("--continuation", s->defaults.continuation_levels,
                      "levels of continuation in the bending weight (-1: automatic from eta / edge length^2)")
      ->check(CLI::Range(-1, 12))
      ->capture_default_str();
  AddLevelsFlag(command, &s->defaults.levels);
  AddToleranceFlags(command, &s->defaults);
  command->add_option("--time-limit", s->defaults.time_limit_seconds,
                      "seconds for the whole solve (0: none); where they run out it stops unconverged and says why")
      ->check(CLI::Validator(
          [](std::string& text) {
            const double seconds = std::strtod(text.c_str(), nullptr);
            return std::isfinite(seconds) && seconds >= 0 ? std::string() : "expected a finite number of seconds >= 0";
          },
          "SECONDS"))
      ->capture_default_str();
  command->add_option("--threads", s->defaults.num_threads, "threads for derivatives and Ceres")
      ->capture_default_str();
  command->add_flag_callback("--full-model", [s]() { s->defaults.reduce_model = false; },
                             "model every vertex and element, also those the fixed vertices make constant");
  command->add_option("--save-scene", s->save_scene, "write these settings as a scene file (docs/scenes.md), then run");
  command->callback([s, ab]() {
    if ((*ab)[0].empty() != (*ab)[1].empty())
      throw Error("give both A and B, or neither (to run the shipped example)");
    if (!(*ab)[0].empty()) s->shapes = {(*ab)[0], (*ab)[1]};
    const int code = RunSettings(*s);
    if (code != 0) throw CommandFailed{code};
  });
}

}  // namespace cli
}  // namespace shellspace
