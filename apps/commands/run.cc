// shellspace run SCENE.json: runs the computation a scene file describes
// (docs/scenes.md), with the same settings, outputs and exit codes as the subcommand
// of its task.
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "commands/scene.h"

namespace shellspace {
namespace cli {
namespace {

// Every task a scene can name. A new task adds its SceneTask here.
std::vector<SceneTask> SceneTasks() {
  return {EnergySceneTask(),  InterpolateSceneTask(), ExtrapolateSceneTask(), TransportSceneTask(),
          CombineSceneTask(), HolonomySceneTask(), TriangleSceneTask(),    ModesSceneTask(),
          MeanSceneTask(),    DistancesSceneTask(),   PgaSceneTask(),        ProjectSceneTask(),
          SplineSceneTask()};
}

struct RunArgs {
  std::string scene;
  OutputOverrides overrides;
  bool check = false;
};

// The task the scene names (reads "task" and "description").
SceneTask SceneTaskOf(SceneReader& scene) {
  std::vector<SceneTask> tasks = SceneTasks();
  std::vector<std::string> names;
  for (const SceneTask& t : tasks) names.push_back(t.name);
  if (!scene.Has("task")) scene.Fail("task", "missing (one of the tasks below)");
  std::string task;
  scene.Choice("task", &task, names);
  std::string description;  // free text for the reader of the file
  scene.String("description", &description);
  for (const SceneTask& t : tasks)
    if (t.name == task) return t;
  scene.Fail("task", "unknown task");  // not reached: Choice checked the name
}

int RunScene(const RunArgs& args) {
  SceneReader scene = OpenScene(args.scene);
  const SceneTask task = SceneTaskOf(scene);
  if (!args.check) return task.run(scene, args.overrides);
  task.check(scene);
  std::printf("%s: a valid %s scene\n", args.scene.c_str(), task.name.c_str());
  return 0;
}

}  // namespace

void CheckScene(SceneReader& scene) { SceneTaskOf(scene).check(scene); }

void RegisterRunCommand(CLI::App* app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* command = app->add_subcommand(
      "run", "Run the computation a scene file describes (JSON: task, shapes, material, fixed vertices, solver, "
             "outputs; see docs/scenes.md). Relative paths are relative to the scene file.");
  command->add_option("SCENE", args->scene, "scene file (.json)")->required();
  command->add_option("--out", args->overrides.dir, "write the outputs to DIR (overrides output.dir)");
  command->add_flag("--json", args->overrides.json, "print the summary as one JSON object (sets output.json)");
  command->add_flag("--quiet", args->overrides.quiet, "no progress on stderr (sets output.quiet)");
  command->add_flag("--keep-unconverged", args->overrides.keep_unconverged,
                    "write the outputs even if the solve does not converge (sets output.keep_unconverged)");
  command->add_flag("--resume", args->overrides.resume,
                    "distances and pga scenes: continue the run journaled in the output folder (docs/scaling.md)");
  command->add_flag("--check", args->check,
                    "only check the scene (keys, values, and every file it names as the run would), run nothing");
  command->callback([args]() {
    const int code = RunScene(*args);
    if (code != 0) throw CommandFailed{code};
  });
}

}  // namespace cli
}  // namespace shellspace
