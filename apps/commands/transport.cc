// shellspace transport / combine / holonomy / triangle: Schild's ladder on shells and
// geodesic triangles (transport.h).
// Each command has one settings struct, filled from its flags or from a scene (tasks
// "transport", "combine", "holonomy", "triangle", docs/scenes.md), and a run function
// taking it.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "commands/commands.h"
#include "commands/scene.h"
#include "shellspace/mesh_io.h"
#include "shellspace/path_io.h"
#include "shellspace/transport.h"

namespace shellspace {
namespace cli {
namespace {

// The examples' shipped meshes (ShippedMesh).
const char* kPlate = "plate.obj";
const char* kPlateBent = "plate_bent.obj";
const char* kPlateRolled = "plate_rolled.obj";
// The examples' variation of the plate (apps/make_data.cc).
const char* kPlateBump = "plate_bump.obj";
const char* kExampleVariation = "plate + 0.05 sin(pi x) sin(pi y) in z";
// The holonomy example's triangle: the plate and this fraction of the way to the bent
// and to the rolled plate.
constexpr double kExampleFraction = 0.25;

// What the ladder commands share.
struct LadderSettings {
  std::vector<std::string> shapes;  // the task's input meshes (flags: all "" runs the example)
  int steps = 4;           // K of each parallelogram's diagonals (even)
  // Variation scale while transported, in (0, 1]; unset: chosen from the estimate of
  // the ladder's error (TransportOptions::epsilon).
  std::optional<double> epsilon;
  MaterialOptions material;
  std::string terms = "both";
  FixedSettings fixed;     // moved linearly in every geodesic (s_D = s_B + s_C - s_A)
  std::string solver = "newton";  // geodesics: newton or ceres
  std::optional<double> absolute_tolerance;  // geodesics' EL floor (default: TransportOptions')
  std::string accuracy = "default";  // preset of both solvers' tolerances (accuracy.h)
  bool warm_start = true;
  bool reuse_factorization = false;  // extrapolation steps
  OutputSettings output;
  std::string save_scene;  // flags only: write these settings as a scene first
};

struct TransportSettings : LadderSettings {  // shapes: base, target, variation
  int rungs = 4;  // N: steps of the geodesic base -> target
};

struct CombineSettings : LadderSettings {  // shapes: s, s', s''
  std::string method = "all";  // A, B, C or all
  int rungs = 4;
};

struct HolonomySettings : LadderSettings {
  // V0, V1, V2, variation. K = 2, eps = 0.1, Newton (Ceres' Gauss-Newton stalls above
  // 1e-8 on a rung of the example triangle: function tolerance).
  HolonomySettings() {
    steps = 2;
    epsilon = 0.1;
  }
  double fraction = 1.0;  // V1, V2 are taken this fraction of the way from V0 (linear blend)
  int edge_steps = 2;
};

struct TriangleSettings : LadderSettings {  // shapes: V0, V1, V2; steps: K of the spokes
  TriangleSettings() { steps = 2; }
  double fraction = 1.0;  // V1, V2 are taken this fraction of the way from V0 (linear blend)
  int edge_steps = 4;
};

// The keys every ladder task has (docs/scenes.md), `count` shapes; `ladder` false for
// the triangle, which has no parallelograms (no epsilon, warm start or extrapolation).
void ReadLadder(SceneReader& scene, LadderSettings* s, size_t count, bool ladder = true) {
  ReadShapes(scene, &s->shapes, count);
  scene.Integer("steps", &s->steps, ladder ? 2 : 1, 100000);
  if (ladder && s->steps % 2 != 0)
    scene.Fail("steps", "must be even (each half of a diagonal has K/2 steps), got " + std::to_string(s->steps));
  if (ladder) scene.NumberOrAuto("epsilon", &s->epsilon, 0.0, 1.0, true);
  ReadMaterial(scene, &s->material, &s->terms);
  ReadFixed(scene, &s->fixed);
  SceneReader solver = scene.Object("solver");
  ReadAccuracy(solver, &s->accuracy, nullptr);
  solver.Choice("method", &s->solver, Names<InterpolationSolver>());
  double tolerance = 0.0;
  if (solver.Has("absolute_tolerance")) solver.Number("absolute_tolerance", &tolerance, 0.0), s->absolute_tolerance = tolerance;
  else solver.Number("absolute_tolerance", &tolerance);  // marks the key as known
  if (ladder) {
    solver.Bool("warm_start", &s->warm_start);
    solver.Bool("reuse_factorization", &s->reuse_factorization);
  }
  solver.Finish();
  ReadOutput(scene, &s->output, true);
}

nlohmann::json WriteLadder(const std::string& task, const LadderSettings& s, bool ladder = true) {
  nlohmann::json scene = {{"task", task}};
  WriteShapes(s.shapes, &scene);
  scene["steps"] = s.steps;
  if (ladder) scene["epsilon"] = s.epsilon ? nlohmann::json(*s.epsilon) : nlohmann::json("auto");
  WriteMaterial(s.material, s.terms, &scene);
  WriteFixed(s.fixed, &scene);
  scene["solver"] = {{"method", s.solver}};
  if (ladder) {
    scene["solver"]["warm_start"] = s.warm_start;
    scene["solver"]["reuse_factorization"] = s.reuse_factorization;
  }
  scene["solver"]["accuracy"] = s.accuracy;
  if (s.absolute_tolerance) scene["solver"]["absolute_tolerance"] = *s.absolute_tolerance;
  WriteOutput(s.output, &scene);
  return scene;
}

void ReadScene(SceneReader& scene, TransportSettings* s) {
  ReadLadder(scene, s, 3);
  scene.Integer("rungs", &s->rungs, 1, 100000);
}

nlohmann::json WriteScene(const TransportSettings& s) {
  nlohmann::json scene = WriteLadder("transport", s);
  scene["rungs"] = s.rungs;
  return scene;
}

// The --method values: CombineMethod's names, or all of them.
std::vector<std::string> CombineChoices() {
  std::vector<std::string> choices = Names<CombineMethod>();
  choices.push_back("all");
  return choices;
}

void ReadScene(SceneReader& scene, CombineSettings* s) {
  ReadLadder(scene, s, 3);
  scene.Choice("method", &s->method, CombineChoices());
  scene.Integer("rungs", &s->rungs, 1, 100000);
}

nlohmann::json WriteScene(const CombineSettings& s) {
  nlohmann::json scene = WriteLadder("combine", s);
  scene["method"] = s.method;
  scene["rungs"] = s.rungs;
  return scene;
}

void ReadScene(SceneReader& scene, HolonomySettings* s) {
  ReadLadder(scene, s, 4);
  scene.Number("fraction", &s->fraction, 0.0, std::numeric_limits<double>::infinity(), true);
  scene.Integer("edge_steps", &s->edge_steps, 1, 100000);
}

nlohmann::json WriteScene(const HolonomySettings& s) {
  nlohmann::json scene = WriteLadder("holonomy", s);
  scene["fraction"] = s.fraction;
  scene["edge_steps"] = s.edge_steps;
  return scene;
}

void ReadScene(SceneReader& scene, TriangleSettings* s) {
  ReadLadder(scene, s, 3, false);
  scene.Number("fraction", &s->fraction, 0.0, std::numeric_limits<double>::infinity(), true);
  scene.Integer("edge_steps", &s->edge_steps, 1, 100000);
}

nlohmann::json WriteScene(const TriangleSettings& s) {
  nlohmann::json scene = WriteLadder("triangle", s, false);
  scene["fraction"] = s.fraction;
  scene["edge_steps"] = s.edge_steps;
  return scene;
}

// Flags only: no shape given runs the example's; some but not all is an error.
bool UseExample(LadderSettings* s, const std::vector<std::string>& example, const std::string& names) {
  const size_t given = std::count_if(s->shapes.begin(), s->shapes.end(), [](const std::string& f) { return !f.empty(); });
  if (given == s->shapes.size()) return false;
  if (given > 0) throw Error("give " + names + ", or none (to run the shipped example)");
  s->shapes.clear();
  for (const std::string& name : example) s->shapes.push_back(ShippedMesh(name));
  return true;
}

// The validated inputs, material and options of a ladder run.
struct LadderRun {
  InputShapes in;
  Material material;
  TransportOptions options;
};

// Loads the shapes (V_i = V_0 + fraction (V_i - V_0) for i >= 1, the last one only if
// `blend_last`: elsewhere it is a variation of V_0), resolves the material and fixed
// vertices; errors name `task`.
LadderRun PrepareLadder(const LadderSettings& s, const std::string& task, double fraction = 1.0,
                        bool blend_last = false) {
  LadderRun run;
  run.material = EffectiveMaterial(s.material, ParseTerms(s.terms), false, task);
  run.in = LoadInputShapes(s.shapes);
  if (fraction != 1.0)
    for (size_t i = 1; i + (blend_last ? 0 : 1) < run.in.shapes.size(); ++i)
      run.in.shapes[i] = Blend(run.in.shapes[0], run.in.shapes[i], fraction);
  TransportOptions& options = run.options;
  options.num_steps = s.steps;
  options.epsilon = s.epsilon;
  options.warm_start = s.warm_start;
  options.fixed.mask = ResolveFixedMask(s.fixed, run.in.topology, run.in.shapes[0], task);
  if (s.solver != "newton" && s.solver != "ceres") throw Error("--solver must be newton or ceres, got " + s.solver);
  options.interpolation.solver =
      ParseName<InterpolationSolver>(s.solver, task);
  ApplyAccuracy(ParseName<Accuracy>(s.accuracy, "accuracy"), &options);  // before the explicit settings
  if (s.absolute_tolerance) {
    options.interpolation.absolute_tolerance = *s.absolute_tolerance;
    options.interpolation.continue_to_rounding_floor = false;  // an explicit tolerance wins over the preset
  }
  options.extrapolation.reuse_factorization = s.reuse_factorization;
  options.progress = ProgressPrinter(s.output.quiet || s.output.json);
  return run;
}

// The summary's settings of a ladder run.
SummaryRun LadderSummaryRun(const LadderSettings& s, const LadderRun& run, std::vector<std::string> files = {}) {
  return {run.in.topology, run.options.fixed.mask, run.material, s.terms, s.solver, s.accuracy, std::move(files)};
}

// ", chosen: estimated error 1.2e-4" after an automatic eps; empty after a given one.
std::string EpsilonNote(const TransportResult& r) {
  if (std::isnan(r.epsilon_error)) return "";
  char note[80];
  std::snprintf(note, sizeof(note), ", chosen: estimated error %.2g", r.epsilon_error);
  return note;
}

// The flags of every ladder command; `ladder` false for the triangle (no
// parallelograms: --steps is the spokes' K, no epsilon, warm start or extrapolation).
void AddLadderFlags(CLI::App* command, LadderSettings* s, bool ladder = true) {
  if (ladder) {
    command->add_option("--steps,-K", s->steps, "steps K of each parallelogram's diagonals (even)")
        ->capture_default_str();
    command
        ->add_option_function<std::string>(
            "--epsilon",
            [s](const std::string& text) {
              const std::optional<double> value = ParseNumberOrAuto(text, "--epsilon", "a number in (0, 1]", false);
              if (value && !(*value > 0.0 && *value <= 1.0))
                throw Error("--epsilon: must be in (0, 1] or auto, got " + text);
              s->epsilon = value;
            },
            "scale the variation by this in (0, 1] while it is transported, then back; auto: the largest "
            "(1-2-5 steps from 1 down to " + nlohmann::json(TransportOptions::kMinimumAutomaticEpsilon).dump() +
                ") whose estimated error of the transported variation is at most " +
                nlohmann::json(TransportOptions().epsilon_tolerance).dump())
        ->default_str(s->epsilon ? nlohmann::json(*s->epsilon).dump() : "auto");
  } else {
    command->add_option("--steps,-K", s->steps, "steps K of the spokes barycenter -> vertex")->capture_default_str();
  }
  s->material.AddTo(command);
  AddAccuracyFlag(command, &s->accuracy, nullptr);
  AddTermsFlag(command, &s->terms);
  AddFixedFlags(command, &s->fixed,
                "file of zero-based vertex indices moved linearly in every geodesic (s_D = s_B + s_C - s_A)");
  AddChoice<InterpolationSolver>(command, "--solver", &s->solver,
      "geodesics: newton (exact Newton) or ceres (Gauss-Newton)");
  char tolerance[32];
  std::snprintf(tolerance, sizeof(tolerance), "%g",
                s->absolute_tolerance.value_or(TransportOptions().interpolation.absolute_tolerance));
  command->add_option("--absolute-tolerance", s->absolute_tolerance,
                      std::string("absolute floor of the geodesics' EL tolerance (default ") + tolerance + ")");
  if (ladder) {
    command->add_flag_callback("--no-warm-start", [s]() { s->warm_start = false; },
                               "solve every rung's geodesics from scratch");
    command->add_flag("--reuse-factorization", s->reuse_factorization, "extrapolation: keep the LU while cheaper");
  }
  AddOutputFlags(command, &s->output, "write the shapes and DIR/summary.json", "per-rung");
  command->add_option("--save-scene", s->save_scene, "write these settings as a scene file (docs/scenes.md), then run");
}

int RunSettings(const TransportSettings& settings) {
  TransportSettings s = settings;
  if (UseExample(&s, {kPlate, kPlateBent, kPlateBump}, "BASE, TARGET and VARIATION"))
    std::cerr << "shellspace: example: transport " << s.shapes[0] << " -> " << s.shapes[1] << ", variation "
              << kExampleVariation << "\n";
  if (s.rungs < 1) throw Error("--rungs must be >= 1, got " + std::to_string(s.rungs));
  const LadderRun run = PrepareLadder(s, "transport");
  const InputShapes& in = run.in;
  const TransportOptions& options = run.options;
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  InterpolationReport base_report;
  const Path base = Geodesic(in.topology, in.shapes[0], in.shapes[1], s.rungs, run.material, options, &base_report);
  if (options.progress) options.progress("base geodesic: " + base_report.message);
  const TransportResult r = Transport(in.topology, base, in.shapes[2], run.material, options);
  std::vector<std::string> files;
  const bool converged = base_report.converged && r.converged;
  const std::string out = OutputFolder(s.output.dir, converged, s.output.keep_unconverged);
  if (!out.empty()) {
    files = WritePathShapes(out, base, in.topology.faces, in.extension, "base");
    files.push_back(WriteShape(out, "transported", r.shape, in));
    files.push_back(WriteShape(out, "variation", in.shapes[2], in));  // the folder shows before and after
  }
  const nlohmann::json summary = internal::TransportSummaryJson(options, s.rungs, base_report, base.back(), r,
                                                                in.shapes[0], in.shapes[2], LadderSummaryRun(s, run, files));
  char text[480];
  std::snprintf(text, sizeof(text),
                "transported along %d rungs (K = %d, eps = %g%s): W[target, transported] %.12g (variation W %.12g), "
                "%.2f s (+ %.2f s base geodesic)\n%s\n",
                s.rungs, s.steps, r.epsilon, EpsilonNote(r).c_str(), summary["transported_energy"]["total"].get<double>(),
                summary["variation_energy"]["total"].get<double>(), r.seconds, base_report.seconds, r.message.c_str());
  return FinishRun(s.output, out, "transport", summary, converged, base_report.converged ? r.message : base_report.message,
                text);
}

int RunSettings(const CombineSettings& settings) {
  CombineSettings s = settings;
  if (UseExample(&s, {kPlate, kPlateBent, kPlateBump}, "S, S1 and S2"))
    std::cerr << "shellspace: example: combine s = " << s.shapes[0] << ", s' = " << s.shapes[1] << ", s'' = "
              << kExampleVariation << "\n";
  using Method = NamedValue<CombineMethod>;
  std::vector<Method> methods;
  for (const Method& m : NameTable<CombineMethod>())
    if (s.method == "all" || s.method == m.name) methods.push_back(m);
  if (methods.empty()) throw Error("--method must be A, B, C or all, got " + s.method);
  const LadderRun run = PrepareLadder(s, "combine");
  const InputShapes& in = run.in;
  const TransportOptions& options = run.options;
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  nlohmann::json results = nlohmann::json::object();
  std::vector<Positions> shapes;
  std::string text, message;
  bool converged = true;
  for (const Method& m : methods) {
    if (options.progress) options.progress(std::string("method ") + m.name);
    const CombineResult r = Combine(in.topology, in.shapes[0], in.shapes[1], in.shapes[2], m.value, s.rungs,
                                    run.material, options);
    const nlohmann::json j = internal::CombineMethodJson(options, r, in.shapes[0], LadderSummaryRun(s, run));
    results[m.name] = j;
    shapes.push_back(r.transport.shape);
    if (!r.transport.converged && converged) {
      converged = false;
      message = std::string("method ") + m.name + ": " + r.transport.message;
    }
    char line[200];
    std::snprintf(line, sizeof(line), "(%s) W[s, s'''] %.12g, %.2f s, %s\n", m.name,
                  j["energy_from_s"]["total"].get<double>(), r.transport.seconds, r.transport.message.c_str());
    text += line;
  }
  // How far the methods' results are apart (holonomy, paper Fig. 7): max vertex distance.
  nlohmann::json differences = nlohmann::json::object();
  for (size_t i = 0; i < methods.size(); ++i)
    for (size_t j = i + 1; j < methods.size(); ++j) {
      const double d = (RigidlyAligned(shapes[j], shapes[i]) - shapes[i]).rowwise().norm().maxCoeff();
      differences[std::string(methods[i].name) + methods[j].name] = d;
      text += std::string("max distance ") + methods[i].name + "-" + methods[j].name + ": " + std::to_string(d) + "\n";
    }
  const std::string out = OutputFolder(s.output.dir, converged, s.output.keep_unconverged);
  for (size_t i = 0; i < methods.size(); ++i)
    results[methods[i].name]["file"] = WriteShape(out, std::string("combined_") + methods[i].name, shapes[i], in);
  const nlohmann::json summary = {{"methods", results}, {"num_rungs", s.rungs}, {"differences", differences},
                                  {"converged", converged}};
  return FinishRun(s.output, out, "combine", summary, converged, message, text);
}

int RunSettings(const HolonomySettings& settings) {
  HolonomySettings s = settings;
  if (UseExample(&s, {kPlate, kPlateBent, kPlateRolled, kPlateBump}, "V0, V1, V2 and VARIATION")) {
    s.fraction = kExampleFraction;
    std::cerr << "shellspace: example: holonomy around plate, " << kExampleFraction << " of the way to "
              << s.shapes[1] << " and to " << s.shapes[2] << "; variation " << kExampleVariation << "\n";
  }
  const LadderRun run = PrepareLadder(s, "holonomy", s.fraction);
  const InputShapes& in = run.in;
  const TransportOptions& options = run.options;
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  const HolonomyResult h = Holonomy(in.topology, {in.shapes[0], in.shapes[1], in.shapes[2]}, in.shapes[3],
                                    s.edge_steps, run.material, options);
  std::vector<std::string> files;
  const std::string out = OutputFolder(s.output.dir, h.transport.converged, s.output.keep_unconverged);
  if (!out.empty()) {
    files = WritePathShapes(out, h.loop, in.topology.faces, in.extension, "loop");
    files.push_back(WriteShape(out, "returned", h.returned, in));
    files.push_back(WriteShape(out, "variation", in.shapes[3], in));  // the start the return is compared with
  }
  const nlohmann::json summary =
      internal::HolonomySummaryJson(options, s.edge_steps, in.shapes[0], h, LadderSummaryRun(s, run, files));
  char text[300];
  std::snprintf(text, sizeof(text), "holonomy: L2 distance %.6e of a variation of L2 norm %.6e (relative %.3e), %.2f s\n%s\n",
                h.distance, h.variation_norm, h.distance / h.variation_norm, h.transport.seconds,
                h.transport.message.c_str());
  return FinishRun(s.output, out, "holonomy", summary, h.transport.converged, h.transport.message, text);
}

int RunSettings(const TriangleSettings& settings) {
  TriangleSettings s = settings;
  if (UseExample(&s, {kPlate, kPlateBent, kPlateRolled}, "V0, V1 and V2")) {
    s.fraction = kExampleFraction;
    std::cerr << "shellspace: example: geodesic triangle of the plate, " << kExampleFraction << " of the way to "
              << s.shapes[1] << " and to " << s.shapes[2] << "\n";
  }
  if (s.steps < 1) throw Error("--steps must be >= 1, got " + std::to_string(s.steps));
  if (s.edge_steps < 1) throw Error("--edge-steps must be >= 1, got " + std::to_string(s.edge_steps));
  const LadderRun run = PrepareLadder(s, "triangle", s.fraction, true);  // V1 and V2 are vertices
  const InputShapes& in = run.in;
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  const TriangleResult t = GeodesicTriangle(in.topology, {in.shapes[0], in.shapes[1], in.shapes[2]}, s.edge_steps,
                                            s.steps, run.material, run.options);
  std::vector<std::string> files;
  const std::string out = OutputFolder(s.output.dir, t.converged, s.output.keep_unconverged);
  if (!out.empty()) {
    for (int e = 0; e < 3; ++e)
      for (const auto& [prefix, path] : {std::pair<std::string, const Path*>{"edge", &t.edges[e]}, {"spoke", &t.spokes[e]}}) {
        const std::vector<std::string> written =
            WritePathShapes(out, *path, in.topology.faces, in.extension, prefix + std::to_string(e));
        files.insert(files.end(), written.begin(), written.end());
      }
    files.push_back(WriteShape(out, "barycenter", t.barycenter, in));
  }
  int farther = 0;
  for (const TriangleEdgePoint& p : t.points) farther += p.distance > p.flat;
  const nlohmann::json summary =
      internal::TriangleSummaryJson(s.edge_steps, s.steps, t, LadderSummaryRun(s, run, files));
  char text[400];
  std::snprintf(text, sizeof(text),
                "geodesic triangle: edge lengths %.6g %.6g %.6g; barycenter at distances %.6g %.6g %.6g from the "
                "vertices; %d of %zu edge points farther from it than in the flat comparison triangle; %.2f s\n%s\n",
                t.edge_lengths[0], t.edge_lengths[1], t.edge_lengths[2], t.vertex_distances[0], t.vertex_distances[1],
                t.vertex_distances[2], farther, t.points.size(), t.seconds, t.message.c_str());
  return FinishRun(s.output, out, "triangle", summary, t.converged, t.message, text);
}

// The positional mesh arguments {name, help}, filling shapes (flags only).
using Arguments = std::vector<std::pair<std::string, std::string>>;

// Registers subcommand `name` of settings `Settings`: the mesh arguments, its own
// flags (`add`), the ladder flags, and the run.
template <typename Settings>
void AddLadderCommand(CLI::App* app, const std::string& name, const std::string& help, const Arguments& arguments,
                      const std::function<void(CLI::App*, Settings*)>& add, bool ladder = true) {
  auto s = std::make_shared<Settings>();
  CLI::App* command = app->add_subcommand(name, help);
  s->shapes.resize(arguments.size());
  for (size_t i = 0; i < arguments.size(); ++i) command->add_option(arguments[i].first, s->shapes[i], arguments[i].second);
  add(command, s.get());
  AddLadderFlags(command, s.get(), ladder);
  SetRunCallback(command, s);
}

}  // namespace

SceneTask TransportSceneTask() { return MakeSceneTask<TransportSettings>("transport"); }
SceneTask CombineSceneTask() { return MakeSceneTask<CombineSettings>("combine"); }
SceneTask HolonomySceneTask() { return MakeSceneTask<HolonomySettings>("holonomy"); }
SceneTask TriangleSceneTask() { return MakeSceneTask<TriangleSettings>("triangle"); }

void RegisterTransportCommands(CLI::App* app) {
  AddLadderCommand<TransportSettings>(
      app, "transport",
      "Parallel transport (Schild's ladder): carries the variation BASE -> VARIATION along the N-step discrete "
      "geodesic BASE -> TARGET, one geodesic parallelogram per step. Writes DIR/transported.EXT (the shape at "
      "TARGET carrying it), DIR/base_*.EXT, DIR/variation.EXT and summary.json. Without arguments: data/plate.obj -> "
      "data/plate_bent.obj carrying a sine bump of the plate (data/plate_bump.obj).",
      {{"BASE", "the shape the variation starts at (OBJ or PLY)"},
       {"TARGET", "where to transport it to (same connectivity)"},
       {"VARIATION", "BASE deformed by the variation"}},
      [](CLI::App* command, TransportSettings* s) {
        command->add_option("--rungs,-N", s->rungs, "steps N of the geodesic BASE -> TARGET (one parallelogram each)")
            ->capture_default_str();
      });
  AddLadderCommand<CombineSettings>(
      app, "combine",
      "Combine two variations S1 = s', S2 = s'' of S = s into s''' (paper Fig. 6): (A) one parallelogram, (B) "
      "transport (s, s'') along the geodesic s -> s', (C) transport (s, s') along s -> s''. Writes "
      "DIR/combined_{A,B,C}.EXT and summary.json. Without arguments: s = data/plate.obj, s' = "
      "data/plate_bent.obj, s'' = a sine bump of the plate (data/plate_bump.obj).",
      {{"S", "the shape both variations start at"}, {"S1", "first variation s'"}, {"S2", "second variation s''"}},
      [](CLI::App* command, CombineSettings* s) {
        command->add_option("--method", s->method, "A, B, C or all")
            ->check(CLI::IsMember(CombineChoices()))
            ->capture_default_str();
        command->add_option("--rungs,-N", s->rungs, "steps of the geodesic transported along in (B) and (C)")
            ->capture_default_str();
      });
  AddLadderCommand<HolonomySettings>(
      app, "holonomy",
      "Transport the variation V0 -> VARIATION around the geodesic triangle V0 -> V1 -> V2 -> V0 and report the "
      "L2(V0) distance (lumped areas, after rigid alignment when nothing is fixed) between the returned and the "
      "initial variation (paper Fig. 11). Writes DIR/loop_*.EXT, DIR/returned.EXT, DIR/variation.EXT and summary.json. Without "
      "arguments: the plate, a quarter of the way to data/plate_bent.obj and to data/plate_rolled.obj, a sine "
      "bump as variation (data/plate_bump.obj).",
      {{"V0", "first vertex, where the variation starts"},
       {"V1", "second vertex"},
       {"V2", "third vertex"},
       {"VARIATION", "V0 deformed by the variation"}},
      [](CLI::App* command, HolonomySettings* s) {
        command->add_option("--edge-steps", s->edge_steps, "steps of each edge geodesic (rungs per edge)")
            ->capture_default_str();
      });
  AddLadderCommand<TriangleSettings>(
      app, "triangle",
      "Geodesic triangle V0 V1 V2 and its barycenter M, the shape of least sum of squared geodesic distances to the "
      "vertices (paper Fig. 10): the edge geodesics, the spokes M -> V_i (K = --steps), and for every inner edge "
      "point P_t the distance d(M, P_t) against Stewart's flat comparison value (farther: positive curvature). "
      "Writes DIR/edge{0,1,2}_*.EXT, DIR/spoke{0,1,2}_*.EXT, DIR/barycenter.EXT and summary.json. Without "
      "arguments: the plate, a quarter of the way to data/plate_bent.obj and to data/plate_rolled.obj.",
      {{"V0", "first vertex"}, {"V1", "second vertex"}, {"V2", "third vertex"}},
      [](CLI::App* command, TriangleSettings* s) {
        command->add_option("--edge-steps", s->edge_steps, "steps of each edge geodesic")->capture_default_str();
        command->add_option("--fraction", s->fraction, "take V1 and V2 this fraction of the way from V0")
            ->capture_default_str();
      },
      false);
}

}  // namespace cli
}  // namespace shellspace
