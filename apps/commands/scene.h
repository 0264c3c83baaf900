// Scenes: one computation described in one JSON file (docs/scenes.md), and the
// settings that the subcommands' flags and the scene files both fill.
//
// Each task (energy, interpolate, extrapolate, transport, combine, holonomy, modes, distances)
// has one settings struct, filled either from its subcommand's flags or from a scene,
// and one run function. This file holds what they share: reading a scene with every key checked (unknown keys,
// wrong types and out-of-range values are errors naming the file and the JSON path
// of the key), the shared sections (shapes, material, terms, fixed and free vertex
// selections, output), writing settings back as a scene (--save-scene), and the
// registry of tasks that `shellspace run SCENE.json` dispatches on.
//
// Adding a task: give its settings struct ReadScene / WriteScene / RunSettings
// functions (the helpers below do the shared sections), define
// `SceneTask NameSceneTask() { return MakeSceneTask<Settings>("name"); }` next to
// them, declare it below and add it to the list in run.cc.
#ifndef SHELLSPACE_APPS_COMMANDS_SCENE_H_
#define SHELLSPACE_APPS_COMMANDS_SCENE_H_

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "commands/commands.h"
#include "shellspace/path_energy.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {
namespace cli {

// Reads one JSON object of a scene. Getters leave the value (its default) unchanged
// when the key is absent; Finish() rejects the keys no getter asked for. Every error
// is a shellspace::Error "FILE: KEY.PATH: what is wrong".
class SceneReader {
 public:
  // `base_dir`: the folder relative file paths are resolved against (the scene's).
  SceneReader(const nlohmann::json& value, std::string file, std::string path, std::string base_dir);

  bool Has(const std::string& key) const;
  void Number(const std::string& key, double* value, double min = -std::numeric_limits<double>::infinity(),
              double max = std::numeric_limits<double>::infinity(), bool exclusive_min = false);
  void Integer(const std::string& key, int* value, int min = std::numeric_limits<int>::min(),
               int max = std::numeric_limits<int>::max());
  // A number as Number, or the string "auto" (nullopt: the library chooses).
  void NumberOrAuto(const std::string& key, std::optional<double>* value, double min, double max,
                    bool exclusive_min = false);
  // An integer as Integer, or the string "auto" (nullopt).
  void IntegerOrAuto(const std::string& key, std::optional<int>* value, int min, int max);
  void Bool(const std::string& key, bool* value);
  void String(const std::string& key, std::string* value);
  void Choice(const std::string& key, std::string* value, const std::vector<std::string>& choices);
  // A file name, resolved against the scene's folder (absolute names stay).
  void FilePath(const std::string& key, std::string* value);
  void FilePaths(const std::string& key, std::vector<std::string>* value);
  void Integers(const std::string& key, std::vector<int>* value, int min, int max);
  void Numbers(const std::string& key, std::vector<double>* value, size_t size);
  // Any number of them, at least min_size.
  void NumberList(const std::string& key, std::vector<double>* value, size_t min_size);
  // A nested object (absent: an empty one) or an array of objects.
  SceneReader Object(const std::string& key);
  std::vector<SceneReader> Objects(const std::string& key);
  // Throws for every key of this object that no getter read.
  void Finish() const;

  [[noreturn]] void Fail(const std::string& key, const std::string& message) const;
  // "FILE: PATH.KEY" for messages.
  std::string Where(const std::string& key = "") const;
  const std::string& file() const { return file_; }

 private:
  // True (the key read) where the key's value is the string "auto"; Fail for another
  // string ("expected <type_name> or \"auto\"").
  bool IsAuto(const std::string& key, const char* type_name);
  const nlohmann::json* Get(const std::string& key, nlohmann::json::value_t type, const char* type_name);
  std::string KeyPath(const std::string& key) const;
  void ReadNumbers(const std::string& key, const nlohmann::json& v, std::vector<double>* value) const;

  nlohmann::json value_;
  std::string file_, path_, base_dir_;
  std::vector<std::string> read_;
};

// Parses FILE as a scene (syntax errors name the file, line and column) and returns
// the reader of its top-level object. "-" reads the scene from standard input
// (relative paths in it are then relative to the working folder).
SceneReader OpenScene(const std::string& file);
// The same for scene text already in memory: `file` names it in messages, relative
// file names resolve against `base_dir`.
SceneReader ParseScene(const std::string& text, const std::string& file, const std::string& base_dir);

// Writes `scene` to FILE atomically (pretty-printed, full precision).
void SaveScene(const std::string& file, const nlohmann::json& scene);

// A set of vertices: the union of what each selector gives.
struct VertexSelection {
  std::vector<int> indices;
  std::vector<std::string> files;   // vertex index files (vertex_selection.h)
  bool boundary = false;            // every boundary loop
  std::vector<int> loops_through;   // the boundary loop through each of these vertices
  std::vector<std::array<int, 2>> rings;       // (vertex, n): vertices within n edges of vertex
  std::vector<std::array<double, 6>> boxes;    // (min x, y, z, max x, y, z) in the first shape
  bool empty() const;
};

// Fixed vertices: `fixed`, plus, when `free` is given, every vertex outside it.
struct FixedSettings {
  VertexSelection fixed;
  VertexSelection free;
  bool restrict_to_free = false;  // a "free" selection was given (even an empty one)
  bool any() const { return !fixed.empty() || restrict_to_free; }
};

// --fixed FILE, --fixed-boundary, --fixed-ring V N, --free-ring V N, --free-box ...
void AddFixedFlags(CLI::App* command, FixedSettings* settings, const std::string& fixed_help);

// The mask (empty if nothing is fixed); `first` is the shape boxes refer to. Errors
// name `where`. Throws if every vertex ends up fixed and `require_free`.
std::vector<bool> ResolveFixedMask(const FixedSettings& settings, const Topology& topology, const Positions& first,
                                   const std::string& where, bool require_free = true);

// Output of a run: folder of files (empty: none), JSON on stdout, progress.
struct OutputSettings {
  std::string dir;
  bool json = false, quiet = false;
  bool keep_unconverged = false;  // write dir also when the run did not converge (OutputFolder)
  bool resume = false;  // continue the journal in dir (distances, pga: collection_run.h)
};

// --out DIR (help `out_help`), --json (the summary as one JSON object and no progress;
// `json_details` appended to its help), --quiet (no `progress` progress, e.g.
// "per-iteration"; "" for any) and --keep-unconverged, into `output`.
void AddOutputFlags(CLI::App* command, OutputSettings* output, const std::string& out_help,
                    const std::string& progress, const std::string& json_details = "");

// Writes DIR/NAME.EXT in the inputs' format (the folder created) and returns its path;
// writes nothing and returns "" for an empty `dir` (OutputFolder's "nothing may be
// written").
std::string WriteShape(const std::string& dir, const std::string& name, const Positions& shape, const InputShapes& in);

// The end of a run: writes the summary into `out` (OutputFolder: empty for none),
// prints it as JSON (--json) or `text`, and turns non-convergence into exit code 3
// (ReportUnconverged, naming `what`).
int FinishRun(const OutputSettings& output, const std::string& out, const char* what, const nlohmann::json& summary,
              bool converged, const std::string& message, const std::string& text);

// Which energy terms a computation includes.
enum class Terms { kBoth, kMembrane, kBending };
Terms ParseTerms(const std::string& name);
std::string TermsName(Terms terms);
// The material a computation uses: eta = 0 for membrane only. Throws for bending only
// unless `allow_bending_only` (it leaves in-plane motions without stiffness).
Material EffectiveMaterial(const MaterialOptions& material, Terms terms, bool allow_bending_only,
                           const std::string& where);

// The solver section's "accuracy" key (preview|default|reference; absent: unchanged):
// stores it and calls `apply` with the preset. Read it before the section's explicit
// tolerances, so that they win. Defined in options.cc next to AddAccuracyFlag.
void ReadAccuracy(SceneReader& solver, std::string* accuracy, const std::function<void(Accuracy)>& apply);

// The solver section's "tolerance", "absolute_tolerance" and "max_iterations" of an
// interpolation or a mean (absent: unchanged). Defined in options.cc next to AddToleranceFlags.
// The solver's "levels": an integer >= 1 or "auto" (InterpolationOptions::levels).
void ReadLevels(SceneReader& solver, int* levels);
void ReadTolerances(SceneReader& solver, InterpolationOptions* options);
void ReadTolerances(SceneReader& solver, MeanOptions* options);
void ReadTolerances(SceneReader& solver, SplineOptions* options);

// The shared sections. Read*: from the scene's top-level reader; Write*: into the
// scene object. Paths are written absolute, so a saved scene runs from anywhere.
// Every file a scene names is checked as the run's reader will check it
// (CheckSceneFile: it exists and is a regular, readable file within the input size
// limit, shellspace/input_files.h), so that `run --check` finds what the run would.
void CheckSceneFile(const SceneReader& scene, const std::string& key, const std::string& path);
// ReadShapes: exactly `count` mesh files, each checked (kAnyNumberOfShapes: any number).
constexpr size_t kAnyNumberOfShapes = std::numeric_limits<size_t>::max();
void ReadShapes(SceneReader& scene, std::vector<std::string>* shapes, size_t count);
void WriteShapes(const std::vector<std::string>& shapes, nlohmann::json* scene);
// A collection task's inputs: "shapes" (any number of mesh files) and "list" (a shape
// list file, CollectionInputs in commands.h); at least one of them, the list and every
// file it names checked.
void ReadCollection(SceneReader& scene, CollectionInputs* inputs);
void WriteCollection(const CollectionInputs& inputs, nlohmann::json* scene);
void ReadMaterial(SceneReader& scene, MaterialOptions* material, std::string* terms);
void WriteMaterial(const MaterialOptions& material, const std::string& terms, nlohmann::json* scene);
void ReadFixed(SceneReader& scene, FixedSettings* fixed);
void WriteFixed(const FixedSettings& fixed, nlohmann::json* scene);
void ReadOutput(SceneReader& scene, OutputSettings* output, bool has_dir);
void WriteOutput(const OutputSettings& output, nlohmann::json* scene);

// --out, --json, --quiet of `run`, which override the scene's output section.
struct OutputOverrides {
  std::string dir;
  bool json = false, quiet = false, keep_unconverged = false;
  bool resume = false;  // (tasks without a journal have nothing to resume)
  void ApplyTo(OutputSettings* output) const;
};

// A task `run` can dispatch to: reads its settings from the scene (which it must
// Finish()), applies the overrides and runs; returns the exit code.
struct SceneTask {
  std::string name;
  std::function<int(SceneReader& scene, const OutputOverrides& overrides)> run;
  // Reads and checks the settings (Finish() included) without running anything.
  std::function<void(SceneReader& scene)> check;
};

// The settings of task `Settings` need: void ReadScene(SceneReader&, Settings*),
// OutputSettings Settings::output, int RunSettings(const Settings&).
template <typename Settings>
SceneTask MakeSceneTask(const std::string& name) {
  return {name, [](SceneReader& scene, const OutputOverrides& overrides) {
            Settings settings;
            ReadScene(scene, &settings);
            scene.Finish();
            overrides.ApplyTo(&settings.output);
            try {
              CheckOutputFolder(settings.output.dir);
              return RunSettings(settings);
            } catch (const Error& e) {
              throw Error(scene.file() + ": " + e.what());
            }
          },
          [](SceneReader& scene) {
            Settings settings;
            ReadScene(scene, &settings);
            scene.Finish();
          }};
}

// The subcommand's callback: RunSettings(*settings) (as MakeSceneTask's), main then
// exits with its code when it is not 0.
template <typename Settings>
void SetRunCallback(CLI::App* command, std::shared_ptr<Settings> settings) {
  command->callback([settings]() {
    const int code = RunSettings(*settings);
    if (code != 0) throw CommandFailed{code};
  });
}

// Checks a whole scene (task, description and the task's keys; every file it names as
// CheckSceneFile does) without computing: `shellspace run --check`, and the scene fuzzer.
void CheckScene(SceneReader& scene);  // run.cc

// The view of `shellspace render --scene` (render.cc): a scene's optional "render"
// section {"up": "+z", "azimuth": 0, "elevation": 10}; unset angles keep the
// renderer's defaults. Every task's scene may carry it; `run` checks and ignores it.
struct RenderView {
  std::string up = "auto";
  std::optional<double> azimuth, elevation;
};
void ReadRenderView(SceneReader& scene, RenderView* view);

// A one-line "modelled of full" comparison of model sizes for the text output.
std::string ModelSizeLine(const ModelSize& modelled, const ModelSize& full);

// The tasks of the subcommands (defined next to them); run.cc lists them.
SceneTask EnergySceneTask();
SceneTask InterpolateSceneTask();
SceneTask ExtrapolateSceneTask();
SceneTask TransportSceneTask();  // transport.cc
SceneTask CombineSceneTask();
SceneTask HolonomySceneTask();
SceneTask TriangleSceneTask();
SceneTask ModesSceneTask();  // modes.cc
SceneTask MeanSceneTask();   // mean.cc
SceneTask SplineSceneTask();  // spline.cc
SceneTask DistancesSceneTask();  // distances.cc
SceneTask PgaSceneTask();    // pga.cc
SceneTask ProjectSceneTask();  // project.cc

// The path as given, made absolute (for saved scenes).
std::string AbsolutePath(const std::string& path);

}  // namespace cli
}  // namespace shellspace

#endif  // SHELLSPACE_APPS_COMMANDS_SCENE_H_
