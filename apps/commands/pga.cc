// shellspace pga SHAPE...: principal geodesic analysis of a collection (pga.h) at its
// geodesic mean (or at a given base point, --base) and the saved model (pga_model_io.h).
// Settings come from the flags or from a scene (task "pga", docs/scenes.md).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands/collection_run.h"
#include "commands/commands.h"
#include "commands/scene.h"
#include "shellspace/mesh_io.h"
#include "shellspace/path_io.h"
#include "shellspace/pga.h"
#include "shellspace/pga_model_io.h"
#include "shellspace/shape.h"

namespace shellspace {
namespace cli {
namespace {

struct PgaSettings {
  CollectionInputs inputs;  // SHAPE... and --list FILE
  std::string base;         // the base point's mesh (empty: the geodesic mean)
  int modes = 0;            // principal geodesics of the first J modes (0: every mode)
  int steps = 4;            // K of the logarithms and exponentials
  std::vector<double> weights;
  std::vector<double> sigmas = DefaultSigmaMultiples();
  MaterialOptions material;
  std::string terms = "both";
  FixedSettings fixed;
  std::string accuracy = "default";
  InterpolationOptions interpolation;  // tolerances, max_iterations
  int threads = DefaultNumThreads();
  OutputSettings output;
  std::string save_scene;
};

void ReadScene(SceneReader& scene, PgaSettings* s) {
  ReadCollection(scene, &s->inputs);
  scene.FilePath("base", &s->base);
  if (!s->base.empty()) CheckSceneFile(scene, "base", s->base);
  scene.Integer("modes", &s->modes, 0, 100000);
  scene.Integer("steps", &s->steps, 1, 100000);
  scene.NumberList("weights", &s->weights, 1);
  scene.NumberList("sigmas", &s->sigmas, 1);
  ReadMaterial(scene, &s->material, &s->terms);
  ReadFixed(scene, &s->fixed);
  SceneReader solver = scene.Object("solver");
  ReadAccuracy(solver, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->interpolation); });
  ReadTolerances(solver, &s->interpolation);
  ReadLevels(solver, &s->interpolation.levels);
  solver.Integer("threads", &s->threads, 1, 256);
  solver.Finish();
  ReadOutput(scene, &s->output, true);
}

nlohmann::json WriteScene(const PgaSettings& s) {
  nlohmann::json scene = {{"task", "pga"}};
  WriteCollection(s.inputs, &scene);
  if (!s.base.empty()) scene["base"] = AbsolutePath(s.base);
  scene["modes"] = s.modes;
  scene["steps"] = s.steps;
  if (!s.weights.empty()) scene["weights"] = s.weights;
  scene["sigmas"] = s.sigmas;
  WriteMaterial(s.material, s.terms, &scene);
  WriteFixed(s.fixed, &scene);
  scene["solver"] = {{"accuracy", s.accuracy},
                     {"tolerance", s.interpolation.relative_tolerance},
                     {"absolute_tolerance", s.interpolation.absolute_tolerance},
                     {"max_iterations", s.interpolation.max_iterations},
                     {"levels", LevelsJson(s.interpolation.levels)},
                     {"threads", s.threads}};
  WriteOutput(s.output, &scene);
  return scene;
}

// PGA at the geodesic mean, or at --base.
GeodesicPgaResult Analyse(const PgaSettings& s, const InputShapes& in, const Positions& base, const Material& material,
                          const PgaOptions& options, bool quiet) {
  GeodesicPgaResult result;
  if (s.base.empty()) {
    GeodesicPgaOptions pipeline;
    pipeline.pga = options;
    pipeline.mean.relative_tolerance = s.interpolation.relative_tolerance;
    pipeline.mean.absolute_tolerance = s.interpolation.absolute_tolerance;
    pipeline.mean.max_iterations = s.interpolation.max_iterations;
    pipeline.mean.num_threads = s.threads;
    pipeline.mean.progress = ProgressPrinter(quiet);
    result = GeodesicPga(in.topology, in.shapes, material, pipeline);
  } else {
    result.model = PrincipalGeodesicAnalysis(in.topology, in.shapes, base, material, options, &result.report);
    result.converged = result.report.converged;
    result.message = result.report.message;
  }
  return result;
}

int RunSettings(const PgaSettings& s) {
  const std::vector<std::string> paths = s.inputs.Paths();
  const int n = static_cast<int>(paths.size());
  if (n < 2) throw Error("pga needs at least 2 shapes (SHAPE... or --list FILE), got " + std::to_string(n));
  if (s.steps < 1) throw Error("--steps must be >= 1, got " + std::to_string(s.steps));
  // The logarithms at the mean of n shapes span n - 1 directions; at another base point n.
  const int max_modes = s.base.empty() ? n - 1 : n;
  if (s.modes < 0 || s.modes > max_modes)
    throw Error("--modes must be between 1 and " + std::to_string(max_modes) + " (" +
                (s.base.empty() ? "n - 1 at the mean of n = " : "the number of shapes, ") + std::to_string(n) +
                "), got " + std::to_string(s.modes));
  if (!s.weights.empty() && static_cast<int>(s.weights.size()) != n)
    throw Error("--weights: " + std::to_string(s.weights.size()) + " weights for " + std::to_string(n) + " shapes");
  if (s.sigmas.empty()) throw Error("--sigmas: give at least one multiple of the standard deviation");
  const Material material = EffectiveMaterial(s.material, ParseTerms(s.terms), false, "pga");
  const InputShapes in = LoadInputShapes(paths);
  const Positions base = s.base.empty() ? in.shapes[0] : LoadCompatiblePositions(s.base, in.topology);
  PgaOptions options;
  options.num_steps = s.steps;
  options.weights = s.weights;
  options.fixed.mask = ResolveFixedMask(s.fixed, in.topology, base, "pga");
  options.interpolation = s.interpolation;
  ApplyAccuracy(ParseName<Accuracy>(s.accuracy, "accuracy"), &options.extrapolation);
  // The preset caps a geodesic step's iterations; PGA's shots are longer (PgaOptions).
  options.extrapolation.max_iterations = std::max(options.extrapolation.max_iterations, PgaOptions().extrapolation.max_iterations);
  options.num_threads = s.threads;
  options.extrapolation.num_threads = s.threads;
  // The logarithms over the MPI ranks (or here), journaled in --out; progress from rank 0.
  const CollectionRun run("pga", "logarithm", s.output);
  const bool quiet = run.quiet();
  options.items = run.items();
  options.cancelled = run.cancelled();
  if (!s.save_scene.empty() && run.root()) SaveScene(s.save_scene, WriteScene(s));

  GeodesicPgaResult result;
  try {
    result = Analyse(s, in, base, material, options, quiet);
  } catch (const Cancelled& stop) {
    return run.Stopped(stop);
  }
  if (!run.root()) return 0;
  const PgaModel& model = result.model;
  const PgaReport& report = result.report;
  const int modes = s.modes == 0 ? model.num_modes() : s.modes;
  if (modes > model.num_modes())
    throw Error("--modes " + std::to_string(modes) + " exceeds the rank of the collection's logarithms (" +
                std::to_string(model.num_modes()) + " modes)");
  std::vector<std::vector<Positions>> geodesics(modes);
  bool exp_converged = true;
  const ProgressWithTimeLeft geodesic_progress("pga: principal geodesic", quiet);
  for (int j = 0; j < modes; ++j) {
    bool ok = true;
    geodesics[j] = PrincipalGeodesic(in.topology, model, j, s.sigmas, options.extrapolation, &ok);
    exp_converged = exp_converged && ok;
    geodesic_progress(j + 1, modes, "mode " + std::to_string(j + 1) + (ok ? "" : ", NOT CONVERGED"));
  }
  const bool converged = result.converged && exp_converged;
  const std::string message = !result.converged ? result.message
                              : exp_converged   ? result.message
                                                : "a principal geodesic's exponential did not converge";

  const std::string out = OutputFolder(s.output.dir, converged, s.output.keep_unconverged);
  std::vector<std::string> files;
  nlohmann::json principal = nlohmann::json::array();
  if (!out.empty()) {
    SaveModel(out + "/model", model);
    files.push_back(out + "/model");
    const std::string mean_file = out + "/mean." + in.extension;
    WriteMesh(mean_file, model.mean, in.topology.faces);
    files.push_back(mean_file);
  }
  const Eigen::VectorXd explained = model.ExplainedFractions();
  for (int j = 0; j < modes; ++j) {
    std::vector<std::string> written;
    if (!out.empty()) {
      char prefix[32];
      std::snprintf(prefix, sizeof(prefix), "mode_%02d", j + 1);
      written = WritePathShapes(out, geodesics[j], in.topology.faces, in.extension, prefix);
    }
    files.insert(files.end(), written.begin(), written.end());
    principal.push_back(internal::PrincipalGeodesicJson(model, j, s.sigmas, written));
  }
  Eigen::VectorXd cumulative = explained;
  for (int j = 1; j < cumulative.size(); ++j) cumulative(j) += cumulative(j - 1);
  const nlohmann::json summary = internal::PgaSummaryJson(
      s.steps, s.base.empty() ? "geodesic mean" : AbsolutePath(s.base), result, principal, paths, converged, message,
      {in.topology, options.fixed.mask, material, s.terms, "", s.accuracy, files});
  std::string text;
  char line[200];
  if (s.base.empty()) {
    std::snprintf(line, sizeof(line), "geodesic mean: objective %.12g, %d iterations, EL residual %.3g, %.2f s\n",
                  result.mean_report.objective, result.mean_report.iterations, result.mean_report.el_residual,
                  result.mean_report.seconds);
    text += line;
  }
  std::snprintf(line, sizeof(line), "PGA of %d shapes at %s, K = %d: %d modes, %.2f s\n", n,
                s.base.empty() ? "the geodesic mean" : s.base.c_str(), s.steps, model.num_modes(), report.seconds);
  text += line;
  text += "mode  variance            explained  cumulative\n";
  for (int j = 0; j < model.variances.size(); ++j) {
    std::snprintf(line, sizeof(line), "%4d  %-18.12g  %9.6f  %10.6f\n", j + 1, model.variances(j), explained(j),
                  cumulative(j));
    text += line;
  }
  const int code = FinishRun(s.output, out, "pga", summary, converged, message, text);
  run.Finished();
  return code;
}

}  // namespace

SceneTask PgaSceneTask() { return MakeSceneTask<PgaSettings>("pga"); }

void RegisterPgaCommand(CLI::App* app) {
  auto s = std::make_shared<PgaSettings>();
  CLI::App* command = app->add_subcommand(
      "pga",
      "Principal geodesic analysis of SHAPE... at their geodesic mean m (or --base): logarithms Log_m(s_i) (K-step "
      "geodesics from m), "
      "their covariance in the metric g_m = 1/2 Hess_2 W[m, .], principal directions and variances, principal "
      "geodesics Exp_m(t sigma_j u_j). Writes DIR/mean.EXT, DIR/mode_JJ_*.EXT, the model DIR/model/ (for "
      "`shellspace project`) and DIR/summary.json.");
  s->inputs.AddTo(command, "the collection (OBJ or PLY, one connectivity)");
  command->add_option("--base", s->base, "the base point m (same connectivity; default: the geodesic mean)");
  command->add_option("--modes", s->modes, "principal geodesics of the first J modes (0: every mode)")
      ->capture_default_str();
  command->add_option("--steps,-K", s->steps, "steps K of every logarithm and exponential")->capture_default_str();
  command->add_option("--weights", s->weights, "one weight a_i >= 0 per shape (normalized; default equal)");
  command->add_option("--sigmas", s->sigmas, "the principal geodesics' shapes at these multiples of sigma_j")
      ->capture_default_str();
  s->material.AddTo(command);
  AddAccuracyFlag(command, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->interpolation); });
  AddTermsFlag(command, &s->terms);
  AddFixedFlags(command, &s->fixed, "file of zero-based vertex indices fixed (moving linearly) in every geodesic");
  AddToleranceFlags(command, &s->interpolation);
  AddLevelsFlag(command, &s->interpolation.levels);
  command->add_option("--threads", s->threads, "threads in total (the logarithms run concurrently)")
      ->capture_default_str();
  AddOutputFlags(command, &s->output,
                 "write the mean, principal geodesics, model and summary.json (and the journal DIR/pga.journal "
                 "as the logarithms finish)",
                 "");
  AddResumeFlag(command, &s->output.resume, "pga");
  command->add_option("--save-scene", s->save_scene, "write these settings as a scene file (docs/scenes.md), then run");
  SetRunCallback(command, s);
}

}  // namespace cli
}  // namespace shellspace
