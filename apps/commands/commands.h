// Subcommands of the shellspace tool and the options they share.
#ifndef SHELLSPACE_APPS_COMMANDS_COMMANDS_H_
#define SHELLSPACE_APPS_COMMANDS_COMMANDS_H_

#include <array>
#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "io/summary_json.h"
#include "shellspace/accuracy.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/mean.h"
#include "shellspace/names.h"
#include "shellspace/spline.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {
namespace cli {

// --mu, --lambda, --bending-weight ETA | --thickness DELTA (eta = delta^2).
struct MaterialOptions {
  double mu = Material().mu;
  double lambda = Material().lambda;
  std::optional<double> bending_weight;
  std::optional<double> thickness;

  void AddTo(CLI::App* command);
  // The validated material (defaults: see shellspace/material.h).
  Material ToMaterial() const;
};

// --accuracy preview|default|reference (shellspace/accuracy.h): stores the name in
// *accuracy and calls `apply` with the preset when the flag is given. CLI11 stores
// options in the order they were added: add this flag before --tolerance etc., so that
// explicit flags win over the preset. (Scenes: ReadAccuracy in scene.h.)
void AddAccuracyFlag(CLI::App* command, std::string* accuracy, std::function<void(Accuracy)> apply);

// --tolerance, --absolute-tolerance, --max-iterations of interpolations and means (the
// options' fields of the same names; scenes: ReadTolerances in scene.h).
void AddToleranceFlags(CLI::App* command, InterpolationOptions* options);
void AddToleranceFlags(CLI::App* command, MeanOptions* options);
void AddToleranceFlags(CLI::App* command, SplineOptions* options);

// --levels N|auto into *levels (InterpolationOptions::levels: kAutomaticLevels for
// auto), a one-line Error for anything else; scenes: the solver's "levels" key
// (ReadLevels in scene.h), written by LevelsJson (the integer or "auto").
// `automatic` says what auto means where it is not interpolation's AutomaticLevels.
void AddLevelsFlag(CLI::App* command, int* levels, const std::string& automatic = "");
nlohmann::json LevelsJson(int levels);

// --FLAG NAME for an option enum: one of Names<Enum>() (names.h) into *value, its
// current value shown as the default.
template <typename Enum>
CLI::Option* AddChoice(CLI::App* command, const std::string& flag, std::string* value, const std::string& help) {
  return command->add_option(flag, *value, help)->check(CLI::IsMember(Names<Enum>()))->capture_default_str();
}

// --terms both|membrane of the solving commands (energy also has "bending").
void AddTermsFlag(CLI::App* command, std::string* terms);

// Thrown by a subcommand that has reported its failure itself (message printed,
// outputs written or not as OutputFolder says) and only needs main to exit with `exit_code`.
struct CommandFailed {
  int exit_code;
};

// The tool's shared files, found relative to the running executable (/proc/self/exe,
// symbolic links resolved), never by a source path: EXE_DIR/SHELLSPACE_SHARE_FROM_BIN,
// PREFIX/share/shellspace for PREFIX/bin/shellspace. The build tree mirrors that layout
// (build/bin/shellspace, build/share/shellspace: CMakeLists.txt). It holds render.py
// (the renderer of `render`) and data/ (the shipped meshes, data/collection and
// data/scenes, whose relative mesh paths stay valid there).
std::string ShareDir();
// ShareDir()/data/NAME, a mesh of a built-in example; a one-line error if it is missing.
std::string ShippedMesh(const std::string& name);

// Input shapes that share one connectivity, read from files (notes printed to stderr).
struct InputShapes {
  Topology topology;
  std::vector<Positions> shapes;
  std::string extension;  // of the first file: outputs are written in that format
};
InputShapes LoadInputShapes(const std::vector<std::string>& paths);

// The inputs of a collection command (mean, distances, pga, project): positional
// SHAPE... and --list FILE, a text file of mesh paths, one per line, relative to the
// list file's folder (absolute paths stay); blank lines and lines whose first non-blank
// character is '#' are ignored, and so is white space around a path.
struct CollectionInputs {
  std::vector<std::string> shapes;  // positional SHAPE...
  std::string list;                 // --list FILE ("" : none)
  // Adds SHAPE... (help `shapes_help`) and --list FILE to `command`.
  void AddTo(CLI::App* command, const std::string& shapes_help);
  // The positional shapes, then the list's, in order. Throws a one-line shellspace::Error
  // naming the list ("FILE: cannot read the shape list") or the list's line
  // ("FILE:LINE: PATH: No such file or directory") for a missing list or mesh.
  std::vector<std::string> Paths() const;
};
// The mesh paths of a --list FILE (see CollectionInputs).
std::vector<std::string> ReadShapeList(const std::string& file);

// Progress of a run of many similar items (pairs, paths, shapes), printed to stderr as
// "WHAT DONE/TOTAL: DETAIL (ELAPSED elapsed, about LEFT left)"; the time left is the
// rate so far, elapsed (total - done) / done. Quiet: prints nothing. The clock starts
// at construction.
class ProgressWithTimeLeft {
 public:
  ProgressWithTimeLeft(std::string what, bool quiet);
  void operator()(int done, int total, const std::string& detail = "") const;
  // The line printed for these numbers (seconds as 12.3 s, 4m 05s, 1h 02m).
  static std::string Line(const std::string& what, int done, int total, const std::string& detail, double elapsed);

 private:
  std::string what_;
  bool quiet_;
  std::chrono::steady_clock::time_point start_;
};

// The summaries' pieces and builders, shared with the Python module (io/summary_json.h).
using internal::EnergyJson;
using internal::ModelSizeJson;
using internal::PeakMemoryMegabytes;
using internal::ProblemJson;
using internal::SummaryRun;

// Writes DIR/summary.json (pretty, full precision) atomically.
void WriteSummary(const std::string& folder, const nlohmann::json& summary);

// The output policy of the solving commands (interpolate, extrapolate, transport,
// combine, holonomy, modes and `run` of their scenes; README "Exit codes"): a run that
// did not converge exits 3 and writes nothing into --out DIR, so an existing DIR stays
// byte for byte, unless --keep-unconverged (then it writes as usual and summary.json
// says "converged": false). Returns the folder to write into: `dir`, or "" when nothing
// may be written.
std::string OutputFolder(const std::string& dir, bool converged, bool keep_unconverged);
// Creates output folder `dir` and its parents if missing (a one-line error if it cannot).
void CreateOutputFolder(const std::string& dir);
// Before any work: throws the one-line error CreateOutputFolder or a write into `dir`
// would give at the end of a run (a file in the way, a folder that cannot be written
// or created). Creates nothing: it probes with a temporary folder it removes. Cost: a
// few system calls.
void CheckOutputFolder(const std::string& dir);
// The one error line of an unconverged run ("WHAT did not converge: MESSAGE", and
// whether DIR was left alone or has the unconverged result); returns exit code 3.
int ReportUnconverged(const std::string& what, const std::string& message, const std::string& dir,
                      bool keep_unconverged);
// --keep-unconverged.
void AddKeepUnconvergedFlag(CLI::App* command, bool* keep_unconverged);

// One-line progress messages to stderr, or nothing when quiet.
std::function<void(const std::string&)> ProgressPrinter(bool quiet);

void RegisterEnergyCommand(CLI::App* app);
void RegisterInterpolateCommand(CLI::App* app);
void RegisterExtrapolateCommand(CLI::App* app);
void RegisterRunCommand(CLI::App* app);  // run.cc: scene files (scene.h)
void RegisterDistancesCommand(CLI::App* app);  // distances.cc: distance matrices of collections

// Schild's ladder (transport.cc: transport, combine, holonomy) and metric eigenmodes
// (modes.cc); their settings and scene tasks are next to them (scene.h).
void RegisterTransportCommands(CLI::App* app);
void RegisterModesCommand(CLI::App* app);
// Collections: means (mean.cc).
void RegisterMeanCommand(CLI::App* app);
// Key-frame splines (spline.cc).
void RegisterSplineCommand(CLI::App* app);
void RegisterRenderCommand(CLI::App* app);  // render.cc: pictures of an output folder
// Principal geodesic analysis (pga.cc) and projection onto a saved model (project.cc).
void RegisterPgaCommand(CLI::App* app);
void RegisterProjectCommand(CLI::App* app);
// `shellspace completion bash` (completion.cc, hidden): the bash completion script,
// generated from the options registered on `app` (call it after all the others).
void RegisterCompletionCommand(CLI::App* app);

}  // namespace cli
}  // namespace shellspace

#endif  // SHELLSPACE_APPS_COMMANDS_COMMANDS_H_
