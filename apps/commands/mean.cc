// shellspace mean SHAPE...: the elastic average of a collection, or with --geodesic its
// geodesic (Frechet) mean (mean.h). Settings come from the flags or from a scene (task
// "mean", docs/scenes.md).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "commands/scene.h"
#include "distributed/communicator.h"
#include "shellspace/mean.h"
#include "shellspace/path_io.h"

namespace shellspace {
namespace cli {
namespace {

struct MeanSettings {
  CollectionInputs inputs;
  std::vector<double> weights;  // empty: equal
  bool geodesic = false;
  int steps = 4;  // K of each path (--geodesic)
  MaterialOptions material;
  std::string terms = "both";
  FixedSettings fixed;
  OutputSettings output;
  std::string hessian = "hand", linear_solver = "pcg", ordering = "auto";
  std::string accuracy = "default";
  MeanOptions defaults;  // tolerances, max_iterations, num_threads, reduce_model
  std::string where = "mean";
  std::string save_scene;
};

void ReadScene(SceneReader& scene, MeanSettings* s) {
  s->where = "mean";
  ReadCollection(scene, &s->inputs);
  if (scene.Has("weights")) scene.Numbers("weights", &s->weights, s->inputs.Paths().size());
  scene.Bool("geodesic", &s->geodesic);
  scene.Integer("steps", &s->steps, 1, 100000);
  ReadMaterial(scene, &s->material, &s->terms);
  ReadFixed(scene, &s->fixed);
  SceneReader solver = scene.Object("solver");
  ReadAccuracy(solver, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->defaults); });
  solver.Choice("hessian", &s->hessian, Names<HessianSource>());
  solver.Choice("linear_solver", &s->linear_solver, Names<NewtonLinearSolver>());
  solver.Choice("ordering", &s->ordering, Names<FillOrdering>());
  ReadTolerances(solver, &s->defaults);
  solver.Integer("threads", &s->defaults.num_threads, 1, 256);
  solver.Bool("reduce_model", &s->defaults.reduce_model);
  solver.Finish();
  ReadOutput(scene, &s->output, true);
}

nlohmann::json WriteScene(const MeanSettings& s) {
  nlohmann::json scene = {{"task", "mean"}};
  WriteCollection(s.inputs, &scene);
  if (!s.weights.empty()) scene["weights"] = s.weights;
  scene["geodesic"] = s.geodesic;
  scene["steps"] = s.steps;
  WriteMaterial(s.material, s.terms, &scene);
  WriteFixed(s.fixed, &scene);
  scene["solver"] = {{"accuracy", s.accuracy},
                     {"hessian", s.hessian},
                     {"linear_solver", s.linear_solver},
                     {"ordering", s.ordering},
                     {"tolerance", s.defaults.relative_tolerance},
                     {"absolute_tolerance", s.defaults.absolute_tolerance},
                     {"max_iterations", s.defaults.max_iterations},
                     {"threads", s.defaults.num_threads},
                     {"reduce_model", s.defaults.reduce_model}};
  WriteOutput(s.output, &scene);
  return scene;
}

int RunSettings(const MeanSettings& settings) {
  const MeanSettings& s = settings;
  const std::vector<std::string> paths = s.inputs.Paths();
  if (paths.empty()) throw Error("mean: give at least one shape (SHAPE... or --list FILE)");
  if (!s.weights.empty() && s.weights.size() != paths.size())
    throw Error("mean: " + std::to_string(s.weights.size()) + " weights for " + std::to_string(paths.size()) +
                " shapes");
  if (s.steps < 1) throw Error("--steps must be >= 1, got " + std::to_string(s.steps));
  const Material material = EffectiveMaterial(s.material, ParseTerms(s.terms), false, s.where);
  const InputShapes in = LoadInputShapes(paths);
  MeanOptions options = s.defaults;
  options.weights = s.weights;
  options.fixed.mask = ResolveFixedMask(s.fixed, in.topology, in.shapes[0], s.where);
  options.hessian = ParseName<HessianSource>(s.hessian, s.where);
  options.linear_solver = ParseName<NewtonLinearSolver>(s.linear_solver, s.where);
  options.ordering = ParseName<FillOrdering>(s.ordering, s.where);
  // Under mpirun the ranks share the solve (mean.h); rank 0 reports and writes.
  const distributed::Communicator& world = distributed::Communicator::World();
  options.processes = distributed::AsProcessGroup(world);
  options.progress = ProgressPrinter(s.output.quiet || s.output.json || !world.is_root());
  if (!s.save_scene.empty() && world.is_root()) SaveScene(s.save_scene, WriteScene(s));
  MeanReport report;
  GeodesicMeanResult result;
  if (s.geodesic) {
    result = GeodesicMean(in.topology, in.shapes, s.steps, material, options, &report);
  } else {
    result.mean = ElasticAverage(in.topology, in.shapes, material, options, &report);
  }
  if (!world.is_root()) return report.converged ? 0 : 3;  // (rank 0 reports the exit code's reason)
  const std::string out = OutputFolder(s.output.dir, report.converged, s.output.keep_unconverged);
  std::vector<std::string> files;
  if (!out.empty()) {
    files.push_back(WriteShape(out, "mean", result.mean, in));
    for (std::size_t i = 0; i < result.paths.size(); ++i) {
      if (result.paths[i].empty()) continue;  // a zero weight: no path
      // path_II, zero-padded to sort.
      const std::string number = std::to_string(i);
      const std::size_t digits = std::max<std::size_t>(2, std::to_string(result.paths.size() - 1).size());
      const std::string folder = out + "/path_" + std::string(digits - number.size(), '0') + number;
      for (const std::string& f : WritePathShapes(folder, result.paths[i], in.topology.faces, in.extension))
        files.push_back(f);
    }
  }
  const nlohmann::json summary =
      internal::MeanSummaryJson(s.geodesic, s.steps, report, paths, s.defaults.initial_mean.size() != 0,
                                {in.topology, options.fixed.mask, material, s.terms, "", s.accuracy, files});
  char text[400];
  std::snprintf(text, sizeof(text), "%s of %zu shapes: objective %.12g, %d iterations, EL residual %.3g, %.2f s\n%s\n",
                s.geodesic ? "geodesic mean" : "elastic average", in.shapes.size(), report.objective,
                report.iterations, report.el_residual, report.seconds, report.message.c_str());
  return FinishRun(s.output, out, s.geodesic ? "geodesic mean" : "elastic average", summary, report.converged,
                   report.message, text);
}

}  // namespace

SceneTask MeanSceneTask() { return MakeSceneTask<MeanSettings>("mean"); }

void RegisterMeanCommand(CLI::App* app) {
  auto s = std::make_shared<MeanSettings>();
  CLI::App* command = app->add_subcommand(
      "mean",
      "Elastic average argmin_s sum_i a_i W[s_i, s] of the shapes (the inputs deformed into the mean), or with "
      "--geodesic their geodesic (Frechet) mean argmin sum_i a_i E_K[s_i, ..., s].");
  s->inputs.AddTo(command, "the shapes (OBJ or PLY), one connectivity");
  command->add_option("--weights", s->weights, "a_i >= 0, one per shape (normalized; default: equal)");
  command->add_flag("--geodesic", s->geodesic, "the geodesic mean, with discrete paths of --steps K from each shape");
  command->add_option("--steps,-K", s->steps, "steps K of each path (--geodesic)")->capture_default_str();
  s->material.AddTo(command);
  AddAccuracyFlag(command, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->defaults); });
  AddTermsFlag(command, &s->terms);
  AddFixedFlags(command, &s->fixed,
                "file of zero-based vertex indices held at their weighted average (and linear along the paths)");
  AddOutputFlags(command, &s->output,
      "write DIR/mean.EXT, with --geodesic DIR/path_II/shape_KK.EXT, and DIR/summary.json", "per-iteration");
  AddChoice<HessianSource>(command, "--hessian", &s->hessian,
      "Newton's Hessian: hand (hand-derived) or autodiff (nested Jets)");
  AddChoice<NewtonLinearSolver>(command, "--linear-solver", &s->linear_solver,
      "the elastic average's linear solver: pcg or cholesky (the geodesic mean always uses pcg)");
  AddChoice<FillOrdering>(command, "--ordering", &s->ordering, "fill-reducing ordering: auto, amd, metis, nesdis");
  AddToleranceFlags(command, &s->defaults);
  command->add_option("--threads", s->defaults.num_threads, "threads of the Newton solver")->capture_default_str();
  command->add_flag_callback("--full-model", [s]() { s->defaults.reduce_model = false; },
                             "model every vertex and element, also those the fixed vertices make constant");
  command->add_option("--save-scene", s->save_scene, "write these settings as a scene file (docs/scenes.md), then run");
  SetRunCallback(command, s);
}

}  // namespace cli
}  // namespace shellspace
