// shellspace spline KEY...: the discrete spline through key frames (spline.h).
// Settings come from the flags or from a scene (task "spline", docs/scenes.md).
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "commands/scene.h"
#include "shellspace/accuracy.h"
#include "shellspace/path_io.h"
#include "shellspace/spline.h"

namespace shellspace {
namespace cli {
namespace {

struct SplineSettings {
  CollectionInputs inputs;
  int steps_per_segment = 4;
  std::vector<int> times;  // empty: every steps_per_segment steps
  bool periodic = false;
  MaterialOptions material;
  std::string terms = "both";
  FixedSettings fixed;
  OutputSettings output;
  std::string hessian = "hand", ordering = "auto";
  std::string accuracy = "default";  // preset applied to `defaults` (accuracy.h)
  SplineOptions defaults;  // tolerances, max_iterations, num_threads, reduce_model
  std::string where = "spline";
  std::string save_scene;
};

void ReadScene(SceneReader& scene, SplineSettings* s) {
  s->where = "spline";
  ReadCollection(scene, &s->inputs);
  scene.Integer("steps_per_segment", &s->steps_per_segment, 1, 100000);
  if (scene.Has("times")) scene.Integers("times", &s->times, 0, 1000000);
  scene.Bool("periodic", &s->periodic);
  ReadMaterial(scene, &s->material, &s->terms);
  ReadFixed(scene, &s->fixed);
  SceneReader solver = scene.Object("solver");
  ReadAccuracy(solver, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->defaults); });
  solver.Choice("hessian", &s->hessian, Names<HessianSource>());
  solver.Choice("ordering", &s->ordering, Names<FillOrdering>());
  ReadTolerances(solver, &s->defaults);
  solver.Integer("threads", &s->defaults.num_threads, 1, 256);
  solver.Bool("reduce_model", &s->defaults.reduce_model);
  solver.Finish();
  ReadOutput(scene, &s->output, true);
}

nlohmann::json WriteScene(const SplineSettings& s) {
  nlohmann::json scene = {{"task", "spline"}};
  WriteCollection(s.inputs, &scene);
  scene["steps_per_segment"] = s.steps_per_segment;
  if (!s.times.empty()) scene["times"] = s.times;
  scene["periodic"] = s.periodic;
  WriteMaterial(s.material, s.terms, &scene);
  WriteFixed(s.fixed, &scene);
  scene["solver"] = {{"accuracy", s.accuracy},
                     {"hessian", s.hessian},
                     {"ordering", s.ordering},
                     {"tolerance", s.defaults.relative_tolerance},
                     {"absolute_tolerance", s.defaults.absolute_tolerance},
                     {"max_iterations", s.defaults.max_iterations},
                     {"threads", s.defaults.num_threads},
                     {"reduce_model", s.defaults.reduce_model}};
  WriteOutput(s.output, &scene);
  return scene;
}

// The key frames' indices and K: every steps_per_segment steps, or the given times
// (open: one per key frame, the first 0, the last K; periodic: one more, the period K).
SplineKeyFrames KeyFrames(const SplineSettings& s, std::vector<Positions> shapes, int* K) {
  const int n = static_cast<int>(shapes.size());
  if (s.times.empty()) {
    if (s.steps_per_segment < 1)
      throw Error("--steps-per-segment must be >= 1, got " + std::to_string(s.steps_per_segment));
    *K = s.steps_per_segment * (s.periodic ? n : n - 1);
    return EvenlySpacedKeyFrames(std::move(shapes), s.steps_per_segment);
  }
  const int expected = s.periodic ? n + 1 : n;
  if (static_cast<int>(s.times.size()) != expected)
    throw Error(s.where + ": " + std::to_string(s.times.size()) + " times for " + std::to_string(n) + " key frames (" +
                (s.periodic ? "a periodic spline takes one more, its period" : "one each") + ")");
  for (std::size_t i = 1; i < s.times.size(); ++i)
    if (s.times[i] <= s.times[i - 1])
      throw Error(s.where + ": key-frame times must increase, got " + std::to_string(s.times[i - 1]) + " then " +
                  std::to_string(s.times[i]));
  *K = s.times.back();
  return {std::move(shapes), std::vector<int>(s.times.begin(), s.times.begin() + n)};
}

int RunSettings(const SplineSettings& settings) {
  const SplineSettings& s = settings;
  const std::vector<std::string> paths = s.inputs.Paths();
  const std::size_t minimum = s.periodic ? 2 : 3;
  if (paths.size() < minimum)
    throw Error(s.where + ": " + (s.periodic ? "a periodic spline needs at least 2 key frames, got "
                                             : "an open spline needs at least 3 key frames, got ") +
                std::to_string(paths.size()));
  const Material material = EffectiveMaterial(s.material, ParseTerms(s.terms), false, s.where);
  InputShapes in = LoadInputShapes(paths);
  int K = 0;
  const SplineKeyFrames keys = KeyFrames(s, in.shapes, &K);
  SplineOptions options = s.defaults;
  options.periodic = s.periodic;
  options.fixed.mask = ResolveFixedMask(s.fixed, in.topology, in.shapes[0], s.where);
  options.hessian = ParseName<HessianSource>(s.hessian, s.where);
  options.ordering = ParseName<FillOrdering>(s.ordering, s.where);
  options.progress = ProgressPrinter(s.output.quiet || s.output.json);
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  SplineReport report;
  const Path path = Spline(in.topology, keys, K, material, options, &report);
  const std::string out = OutputFolder(s.output.dir, report.converged, s.output.keep_unconverged);
  std::vector<std::string> files;
  if (!out.empty()) {
    CreateOutputFolder(out);
    files = WritePathShapes(out, path, in.topology.faces, in.extension);
  }
  const nlohmann::json summary = internal::SplineSummaryJson(
      s.periodic, K, keys, paths, report, {in.topology, options.fixed.mask, material, s.terms, "", s.accuracy, files});
  char text[400];
  std::snprintf(text, sizeof(text),
                "%s spline through %zu key frames, K = %d: F %.12g (piecewise geodesic %.12g), %d iterations, "
                "reduced gradient %.3g, %.2f s\n%s\n",
                s.periodic ? "periodic" : "open", paths.size(), K, report.spline_energy, report.piecewise_spline_energy,
                report.iterations, report.residual, report.seconds, report.message.c_str());
  return FinishRun(s.output, out, "spline", summary, report.converged, report.message, text);
}

}  // namespace

SceneTask SplineSceneTask() { return MakeSceneTask<SplineSettings>("spline"); }

void RegisterSplineCommand(CLI::App* app) {
  auto s = std::make_shared<SplineSettings>();
  CLI::App* command = app->add_subcommand(
      "spline",
      "The discrete spline through key frames: the path of least time-discrete squared acceleration "
      "F = 4 K^3 sum_k W[s_k, s~_k], started from the piecewise geodesic through them (docs/splines.md).");
  s->inputs.AddTo(command, "the key frames (OBJ or PLY), one connectivity, in time order");
  command->add_option("--steps-per-segment,-M", s->steps_per_segment, "steps between consecutive key frames")
      ->capture_default_str();
  command->add_option("--times", s->times,
                      "the key frames' step indices instead, increasing: open, one per key frame from 0 to K; "
                      "--periodic, one more, the period K");
  command->add_flag("--periodic", s->periodic, "a closed loop: the last segment returns to the first key frame");
  s->material.AddTo(command);
  AddTermsFlag(command, &s->terms);
  AddFixedFlags(command, &s->fixed,
                "file of zero-based vertex indices moving linearly between the key frames");
  AddOutputFlags(command, &s->output, "write DIR/shape_XX.EXT and DIR/summary.json", "per-iteration");
  AddChoice<HessianSource>(command, "--hessian", &s->hessian,
      "the Hessians' source: hand (hand-derived) or autodiff (nested Jets)");
  AddChoice<FillOrdering>(command, "--ordering", &s->ordering, "fill-reducing ordering: auto, amd, metis, nesdis");
  AddAccuracyFlag(command, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->defaults); });
  AddToleranceFlags(command, &s->defaults);
  command->add_option("--threads", s->defaults.num_threads, "threads of the solvers")->capture_default_str();
  command->add_flag_callback("--full-model", [s]() { s->defaults.reduce_model = false; },
                             "model every vertex and element, also those the fixed vertices make constant");
  command->add_option("--save-scene", s->save_scene, "write these settings as a scene file (docs/scenes.md), then run");
  SetRunCallback(command, s);
}

}  // namespace cli
}  // namespace shellspace
