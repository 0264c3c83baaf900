// shellspace project SHAPE --model DIR: the shape's coordinates in a saved PGA model
// and its reconstruction from the first J modes (pga.h, pga_model_io.h).
// Settings come from the flags or from a scene (task "project", docs/scenes.md).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "commands/scene.h"
#include "shellspace/mesh_io.h"
#include "shellspace/pga.h"
#include "shellspace/pga_model_io.h"
#include "shellspace/shape.h"

namespace shellspace {
namespace cli {
namespace {

struct ProjectSettings {
  std::vector<std::string> shapes = std::vector<std::string>(1);  // the shape
  std::string model;                                              // the model folder
  int modes = 0;                                                  // J (0: every mode of the model)
  std::string accuracy = "default";
  InterpolationOptions interpolation;
  int threads = DefaultNumThreads();
  OutputSettings output;
  std::string save_scene;
};

void ReadScene(SceneReader& scene, ProjectSettings* s) {
  ReadShapes(scene, &s->shapes, 1);
  if (!scene.Has("model")) scene.Fail("model", "missing (the model folder `shellspace pga --out DIR` wrote)");
  scene.FilePath("model", &s->model);
  // The files LoadModel reads (pga_model_io.h), checked as it will read them.
  for (const char* file : {"model.json", "mean.ply", "modes.bin"})
    CheckSceneFile(scene, "model", s->model + "/" + file);
  scene.Integer("modes", &s->modes, 0, 100000);
  SceneReader solver = scene.Object("solver");
  ReadAccuracy(solver, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->interpolation); });
  ReadTolerances(solver, &s->interpolation);
  solver.Integer("threads", &s->threads, 1, 256);
  solver.Finish();
  ReadOutput(scene, &s->output, true);
}

nlohmann::json WriteScene(const ProjectSettings& s) {
  nlohmann::json scene = {{"task", "project"}};
  WriteShapes(s.shapes, &scene);
  scene["model"] = AbsolutePath(s.model);
  scene["modes"] = s.modes;
  scene["solver"] = {{"accuracy", s.accuracy},
                     {"tolerance", s.interpolation.relative_tolerance},
                     {"absolute_tolerance", s.interpolation.absolute_tolerance},
                     {"max_iterations", s.interpolation.max_iterations},
                     {"threads", s.threads}};
  WriteOutput(s.output, &scene);
  return scene;
}

int RunSettings(const ProjectSettings& s) {
  if (s.shapes[0].empty()) throw Error("project: give the SHAPE to project");
  if (s.model.empty()) throw Error("project: give the model folder with --model DIR");
  const PgaModel model = LoadModel(s.model);
  const Topology topology = Topology::FromFaces(model.faces, static_cast<int>(model.mean.rows()));
  const int modes = s.modes == 0 ? model.num_modes() : s.modes;
  if (modes < 1 || modes > model.num_modes())
    throw Error("--modes must be between 1 and the model's " + std::to_string(model.num_modes()) + " modes, got " +
                std::to_string(modes));
  const Positions shape = LoadCompatiblePositions(s.shapes[0], topology);
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  InterpolationOptions interpolation = s.interpolation;
  interpolation.num_threads = s.threads;
  interpolation.progress = ProgressPrinter(s.output.quiet || s.output.json);
  ExtrapolationOptions extrapolation = PgaOptions().extrapolation;
  ApplyAccuracy(ParseName<Accuracy>(s.accuracy, "accuracy"), &extrapolation);
  // The preset caps a geodesic step's iterations; PGA's shots are longer (PgaOptions).
  extrapolation.max_iterations = std::max(extrapolation.max_iterations, PgaOptions().extrapolation.max_iterations);
  extrapolation.num_threads = s.threads;
  const Projection p = Project(topology, model, shape, modes, interpolation, extrapolation);

  const std::string out = OutputFolder(s.output.dir, p.converged, s.output.keep_unconverged);
  std::vector<std::string> files;
  if (!out.empty()) {
    files.push_back(out + "/reconstruction." + MeshExtension(s.shapes[0]));
    std::filesystem::create_directories(out);
    WriteMesh(files.back(), p.reconstruction, model.faces);
  }
  const nlohmann::json summary =
      internal::ProjectionSummaryJson(model, modes, p, AbsolutePath(s.shapes[0]), AbsolutePath(s.model), files);
  std::string text;
  char line[200];
  std::snprintf(line, sizeof(line),
                "projection onto %d of %d modes: W[shape, reconstruction] %.6g, aligned RMS distance %.6g\n", modes,
                model.num_modes(), p.error, p.aligned_rms);
  text += line;
  for (int j = 0; j < modes; ++j) {
    std::snprintf(line, sizeof(line), "mode %3d  c = %-14.8g (%.4g sigma)\n", j + 1, p.coefficients(j),
                  summary["coefficients_in_sigmas"][j].get<double>());
    text += line;
  }
  return FinishRun(s.output, out, "projection", summary, p.converged, p.message, text);
}

}  // namespace

SceneTask ProjectSceneTask() { return MakeSceneTask<ProjectSettings>("project"); }

void RegisterProjectCommand(CLI::App* app) {
  auto s = std::make_shared<ProjectSettings>();
  CLI::App* command = app->add_subcommand(
      "project",
      "Projects SHAPE onto the first J modes of a saved PGA model (`shellspace pga --out`): coefficients "
      "c_j = g_m(Log_m(SHAPE), u_j), the reconstruction Exp_m(sum_j c_j u_j) and its error W[SHAPE, "
      "reconstruction]. Writes DIR/reconstruction.EXT and DIR/summary.json.");
  command->add_option("SHAPE", s->shapes[0], "the shape (OBJ or PLY, the model's connectivity)")->required();
  command->add_option("--model", s->model, "the model folder (DIR/model of `shellspace pga --out DIR`)")->required();
  command->add_option("--modes", s->modes, "J: project onto the first J modes (0: all)")->capture_default_str();
  AddAccuracyFlag(command, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->interpolation); });
  AddToleranceFlags(command, &s->interpolation);
  command->add_option("--threads", s->threads, "threads")->capture_default_str();
  AddOutputFlags(command, &s->output, "write DIR/reconstruction.EXT and DIR/summary.json", "");
  command->add_option("--save-scene", s->save_scene, "write these settings as a scene file (docs/scenes.md), then run");
  SetRunCallback(command, s);
}

}  // namespace cli
}  // namespace shellspace
