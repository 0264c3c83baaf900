// shellspace modes SHAPE: the smallest non-trivial eigenmodes of the metric at SHAPE
// (eigenmodes.h) and, optionally, a geodesic shot along one (paper Figs. 8, 9).
// Settings come from the flags or from a scene (task "modes", docs/scenes.md).
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "commands/scene.h"
#include "shellspace/eigenmodes.h"
#include "shellspace/extrapolation.h"
#include "shellspace/mesh_io.h"
#include "shellspace/path_io.h"

namespace shellspace {
namespace cli {
namespace {

const char* kExampleShape = "hexagon_bump.obj";  // a shipped mesh (ShippedMesh)

struct ModesSettings {
  std::vector<std::string> shapes = std::vector<std::string>(1);  // the shape (flags: "" runs the example)
  int modes = 6;
  bool plain = false;             // G v = lambda v instead of the lumped-mass generalized problem
  std::string hessian = "hand";   // hand or autodiff
  int shoot_mode = -1;            // shoot along this mode (0-based; -1: none)
  double amplitude = 0.1;         // |v|_M of the shot's initial velocity
  int shoot_steps = 10;           // Exponential steps K
  MaterialOptions material;
  std::string terms = "both";
  std::string accuracy = "default";  // preset of the eigensolver's and the shot's tolerances
  OutputSettings output;
  std::string save_scene;  // flags only: write these settings as a scene first
};

void ReadScene(SceneReader& scene, ModesSettings* s) {
  ReadShapes(scene, &s->shapes, 1);
  scene.Integer("modes", &s->modes, 1, 10000);
  scene.Bool("plain", &s->plain);
  scene.Choice("hessian", &s->hessian, Names<HessianSource>());
  SceneReader shoot = scene.Object("shoot");
  shoot.Integer("mode", &s->shoot_mode, -1, s->modes - 1);
  shoot.Number("amplitude", &s->amplitude);
  shoot.Integer("steps", &s->shoot_steps, 1, 100000);
  shoot.Finish();
  SceneReader solver = scene.Object("solver");
  ReadAccuracy(solver, &s->accuracy, nullptr);
  solver.Finish();
  ReadMaterial(scene, &s->material, &s->terms);
  ReadOutput(scene, &s->output, true);
}

nlohmann::json WriteScene(const ModesSettings& s) {
  nlohmann::json scene = {{"task", "modes"}};
  WriteShapes(s.shapes, &scene);
  scene["modes"] = s.modes;
  scene["plain"] = s.plain;
  scene["hessian"] = s.hessian;
  scene["shoot"] = {{"mode", s.shoot_mode}, {"amplitude", s.amplitude}, {"steps", s.shoot_steps}};
  scene["solver"] = {{"accuracy", s.accuracy}};
  WriteMaterial(s.material, s.terms, &scene);
  WriteOutput(s.output, &scene);
  return scene;
}

int RunSettings(const ModesSettings& settings) {
  ModesSettings s = settings;
  if (s.shapes[0].empty()) {
    s.shapes[0] = ShippedMesh(kExampleShape);
    if (s.shoot_mode < 0) s.shoot_mode = 1;
    std::cerr << "shellspace: example: modes " << s.shapes[0] << " --shoot " << s.shoot_mode << "\n";
  }
  if (s.modes < 1) throw Error("--modes must be >= 1, got " + std::to_string(s.modes));
  if (s.shoot_mode >= s.modes) throw Error("--shoot must be below --modes (" + std::to_string(s.modes) + ")");
  if (s.shoot_mode >= 0 && s.shoot_steps < 1) throw Error("--shoot-steps must be >= 1");
  const Material material = EffectiveMaterial(s.material, ParseTerms(s.terms), false, "modes");
  const InputShapes in = LoadInputShapes(s.shapes);
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  EigenmodeOptions options;
  ApplyAccuracy(ParseName<Accuracy>(s.accuracy, "accuracy"), &options);
  options.num_modes = s.modes;
  options.generalized = !s.plain;
  options.hessian = ParseName<HessianSource>(s.hessian, "modes");
  const Eigenmodes e = MetricEigenmodes(in.topology, in.shapes[0], material, options);
  // The shot first: whether it converged decides whether anything is written (OutputFolder).
  ShootingReport report;
  Path path;
  if (s.shoot_mode >= 0) {
    ExtrapolationOptions shoot;
    ApplyAccuracy(ParseName<Accuracy>(s.accuracy, "accuracy"), &shoot);
    shoot.progress = ProgressPrinter(s.output.quiet || s.output.json);
    path = Exponential(in.topology, in.shapes[0], s.amplitude * e.modes[s.shoot_mode], s.shoot_steps, material, shoot,
                       &report);
  }
  const bool converged = s.shoot_mode < 0 || report.converged;
  const std::string out = OutputFolder(s.output.dir, converged, s.output.keep_unconverged);
  std::vector<std::string> files;
  std::vector<std::string> mode_files;
  // The shape itself, which the modes displace (render draws the displacements).
  WriteShape(out, "shape", in.shapes[0], in);
  for (int i = 0; i < s.modes; ++i) {
    std::string file;
    if (!out.empty()) {
      std::filesystem::create_directories(out);
      // The mode as a displaced shape, scaled to a max displacement of 10% of the bounding box.
      const double size = (in.shapes[0].colwise().maxCoeff() - in.shapes[0].colwise().minCoeff()).norm();
      const double scale = 0.1 * size / e.modes[i].rowwise().norm().maxCoeff();
      file = out + "/" + PathShapeName("mode", i, s.modes, in.extension);
      WriteMesh(file, in.shapes[0] + scale * e.modes[i], in.topology.faces);
      files.push_back(file);
    }
    mode_files.push_back(file);
  }
  const std::vector<bool> no_fixed;
  nlohmann::json summary = internal::ModesSummaryJson(e, options, mode_files, s.hessian,
                                                      {in.topology, no_fixed, material, s.terms, "", s.accuracy, {}});
  std::string message;
  if (s.shoot_mode >= 0) {
    nlohmann::json steps = nlohmann::json::array();
    steps.push_back(EnergyJson(report.initial_energy));
    for (const ShootingStep& step : report.steps) steps.push_back(EnergyJson(step.energy));
    std::vector<std::string> shot_files;
    if (!out.empty()) shot_files = WritePathShapes(out, path, in.topology.faces, in.extension, "shot");
    summary["shot"] = {{"mode", s.shoot_mode},
                       {"amplitude", s.amplitude},
                       {"steps_K", s.shoot_steps},
                       {"step_energies", steps},
                       {"expected_step_energy",
                        e.values[s.shoot_mode] * s.amplitude * s.amplitude / (s.shoot_steps * s.shoot_steps)},
                       {"converged", report.converged},
                       {"termination", NameOf(report.termination)},
                       {"message", report.message},
                       {"seconds", report.seconds},
                       {"files", shot_files}};
    message = report.message;
  }
  summary["files"] = files;
  summary["converged"] = converged;
  if (!out.empty()) WriteSummary(out, summary);
  if (s.output.json) {
    std::cout << summary.dump() << "\n";
  } else {
    std::printf("%s eigenvalues of the metric (rigid motions excluded: |lambda| <= %.3g)\n",
                s.plain ? "plain" : "generalized", e.rigid_values.cwiseAbs().maxCoeff());
    for (int i = 0; i < s.modes; ++i) std::printf("%4d  %.12g\n", i, e.values[i]);
    if (s.shoot_mode >= 0)
      std::printf("shot along mode %d: %s, %.2f s\n", s.shoot_mode, message.c_str(),
                  summary["shot"]["seconds"].get<double>());
    if (!out.empty()) std::printf("wrote the modes and summary.json to %s\n", out.c_str());
  }
  if (!converged) return ReportUnconverged("shooting", message, s.output.dir, s.output.keep_unconverged);
  return 0;
}

}  // namespace

SceneTask ModesSceneTask() { return MakeSceneTask<ModesSettings>("modes"); }

void RegisterModesCommand(CLI::App* app) {
  auto s = std::make_shared<ModesSettings>();
  CLI::App* command = app->add_subcommand(
      "modes",
      "The smallest non-trivial eigenpairs of the metric G = 1/2 d_2^2 W[s, s] at SHAPE (generalized with the "
      "lumped vertex areas, or --plain), rigid motions excluded; optionally shoot a discrete geodesic along one "
      "(Exponential). Writes DIR/shape.EXT, DIR/mode_*.EXT, DIR/shot_*.EXT and summary.json. Without SHAPE: "
      "data/hexagon_bump.obj, shooting along mode 1.");
  command->add_option("SHAPE", s->shapes[0], "the shape (OBJ or PLY)");
  command->add_option("--modes", s->modes, "number of non-trivial modes")->capture_default_str();
  command->add_flag("--plain", s->plain, "solve G v = lambda v (no mass matrix)");
  AddChoice<HessianSource>(command, "--hessian", &s->hessian, "hand (hand-derived) or autodiff (nested Jets)");
  command->add_option("--shoot", s->shoot_mode, "shoot along this mode (0-based)");
  command->add_option("--amplitude", s->amplitude, "M-norm of the initial velocity")->capture_default_str();
  command->add_option("--shoot-steps", s->shoot_steps, "steps K of the exponential map")->capture_default_str();
  s->material.AddTo(command);
  AddAccuracyFlag(command, &s->accuracy, nullptr);
  AddTermsFlag(command, &s->terms);
  AddOutputFlags(command, &s->output, "write the modes, the shot and DIR/summary.json", "");
  command->add_option("--save-scene", s->save_scene, "write these settings as a scene file (docs/scenes.md), then run");
  SetRunCallback(command, s);
}

}  // namespace cli
}  // namespace shellspace
