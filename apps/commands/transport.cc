// shellspace transport / combine / holonomy: Schild's ladder on shells (transport.h).
// Each command is a settings struct (commands.h) filled from its flags and a Run
// function taking it, so that scene files can fill the same structs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "shellspace/mesh_io.h"
#include "shellspace/path_io.h"
#include "shellspace/transport.h"

namespace shellspace {
namespace cli {
namespace {

const std::string kPlate = std::string(SHELLSPACE_DATA_DIR) + "/plate.obj";
const std::string kPlateBent = std::string(SHELLSPACE_DATA_DIR) + "/plate_bent.obj";
const std::string kPlateRolled = std::string(SHELLSPACE_DATA_DIR) + "/plate_rolled.obj";
// The examples' variation of the plate: z += h sin(pi x) sin(pi y) on [0, 1]^2.
constexpr double kExampleBumpHeight = 0.05;
// The holonomy example's triangle: the plate and this fraction of the way to the bent
// and to the rolled plate.
constexpr double kExampleFraction = 0.25;

Positions PlateBump(const Positions& plate) {
  Positions bumped = plate;
  for (int v = 0; v < plate.rows(); ++v)
    bumped(v, 2) += kExampleBumpHeight * std::sin(M_PI * plate(v, 0)) * std::sin(M_PI * plate(v, 1));
  return bumped;
}

const char* kExampleVariation = "plate + 0.05 sin(pi x) sin(pi y) in z";

TransportOptions ToOptions(const LadderSettings& s, const InputShapes& in) {
  TransportOptions options;
  options.steps = s.steps;
  options.epsilon = s.epsilon;
  options.warm_start = s.warm_start;
  options.fixed = LoadFixedMask(s.fixed, in.topology.num_vertices);
  if (s.solver != "newton" && s.solver != "ceres") throw Error("--solver must be newton or ceres, got " + s.solver);
  options.interpolation.solver =
      s.solver == "ceres" ? InterpolationSolver::kCeresTrustRegion : InterpolationSolver::kNewton;
  if (s.absolute_tolerance) options.interpolation.absolute_tolerance = *s.absolute_tolerance;
  options.extrapolation.reuse_factorization = s.reuse_factorization;
  options.progress = ProgressPrinter(s.quiet || s.json);
  return options;
}

nlohmann::json RungsJson(const TransportResult& r) {
  nlohmann::json rungs = nlohmann::json::array();
  for (const ParallelogramReport& p : r.rungs) {
    nlohmann::json extrapolation = nlohmann::json::array();
    for (const ExtrapolationReport& e : p.extrapolation)
      extrapolation.push_back({{"iterations", e.iterations}, {"residual", e.residual}, {"seconds", e.seconds}});
    rungs.push_back({{"converged", p.converged},
                     {"seconds", p.seconds},
                     {"diagonal",
                      {{"iterations", p.diagonal.iterations + p.diagonal.coarse_iterations},
                       {"el_residual", p.diagonal.el_residual},
                       {"path_energy", p.diagonal.path_energy},
                       {"seconds", p.diagonal.seconds}}},
                     {"half",
                      {{"iterations", p.half.iterations + p.half.coarse_iterations},
                       {"el_residual", p.half.el_residual},
                       {"seconds", p.half.seconds}}},
                     {"extrapolation", extrapolation}});
  }
  return rungs;
}

// What every ladder summary has: settings, the result's energies, convergence, timing.
nlohmann::json LadderJson(const LadderSettings& s, const InputShapes& in, const Material& material,
                          const TransportOptions& options, const TransportResult& r, const Positions& base_end) {
  return {{"steps_K", s.steps},
          {"epsilon", s.epsilon},
          {"rungs", RungsJson(r)},
          {"transported_energy", EnergyJson(ElasticEnergy(in.topology, base_end, r.shape, material))},
          {"max_displacement", r.variation.rowwise().norm().maxCoeff()},
          {"converged", r.converged},
          {"message", r.message},
          {"seconds", r.seconds},
          {"peak_memory_mb", PeakMemoryMegabytes()},
          {"vertices", in.topology.num_vertices},
          {"faces", in.topology.num_faces()},
          {"fixed_vertices", std::count(options.fixed.begin(), options.fixed.end(), true)},
          {"material", {{"mu", material.mu}, {"lambda", material.lambda}, {"bending_weight", material.bending_weight}}},
          {"solver", s.solver}};
}

std::string WriteShape(const std::string& dir, const std::string& name, const Positions& shape, const InputShapes& in) {
  if (dir.empty()) return "";
  std::filesystem::create_directories(dir);
  const std::string path = dir + "/" + name + "." + in.extension;
  WriteMesh(path, shape, in.topology.faces);
  return path;
}

// Prints or emits the summary, writes it, and turns non-convergence into exit code 3.
int Finish(const LadderSettings& s, const char* what, const nlohmann::json& summary, bool converged,
           const std::string& message, const std::string& text) {
  if (!s.out.empty()) WriteSummary(s.out, summary);
  if (s.json) {
    std::cout << summary.dump() << "\n";
  } else {
    std::printf("%s", text.c_str());
    if (!s.out.empty()) std::printf("wrote the shapes and summary.json to %s\n", s.out.c_str());
  }
  if (!converged) {
    std::cerr << "shellspace: error: " << what << " did not converge: " << message << "\n";
    return 3;
  }
  return 0;
}

void AddLadderFlags(CLI::App* command, LadderSettings* s) {
  command->add_option("--steps,-K", s->steps, "steps K of each parallelogram's diagonals (even)")
      ->capture_default_str();
  command->add_option("--epsilon", s->epsilon,
                      "scale the variation by this in (0, 1] while it is transported, then back")
      ->capture_default_str();
  s->material.AddTo(command);
  command->add_option("--fixed", s->fixed,
                      "file of zero-based vertex indices moved linearly in every geodesic (s_D = s_B + s_C - s_A)");
  command->add_option("--solver", s->solver, "geodesics: newton (exact Newton) or ceres (Gauss-Newton)")
      ->check(CLI::IsMember({"newton", "ceres"}))
      ->capture_default_str();
  command->add_option("--absolute-tolerance", s->absolute_tolerance,
                      "absolute floor of the geodesics' EL tolerance (default 1e-10)");
  command->add_flag_callback("--no-warm-start", [s]() { s->warm_start = false; },
                             "solve every rung's geodesics from scratch");
  command->add_flag("--reuse-factorization", s->reuse_factorization, "extrapolation: keep the LU while cheaper");
  command->add_option("--out", s->out, "write the shapes and DIR/summary.json");
  command->add_flag("--json", s->json, "print the summary as one JSON object (and no progress)");
  command->add_flag("--quiet", s->quiet, "no per-rung progress on stderr");
}

}  // namespace

int RunTransport(const TransportSettings& settings) {
  TransportSettings s = settings;
  const bool example = s.base.empty();
  if (example != s.target.empty() || example != s.variation.empty())
    throw Error("give BASE, TARGET and VARIATION, or none (to run the shipped example)");
  if (s.rungs < 1) throw Error("--rungs must be >= 1, got " + std::to_string(s.rungs));
  InputShapes in = example ? LoadInputShapes({kPlate, kPlateBent}) : LoadInputShapes({s.base, s.target, s.variation});
  if (example) {
    in.shapes.push_back(PlateBump(in.shapes[0]));
    std::cerr << "shellspace: example: transport " << kPlate << " -> " << kPlateBent << ", variation "
              << kExampleVariation << "\n";
  }
  const Material material = s.ladder.material.ToMaterial();
  const TransportOptions options = ToOptions(s.ladder, in);
  InterpolationReport base_report;
  const Path base = Geodesic(in.topology, in.shapes[0], in.shapes[1], s.rungs, material, options, &base_report);
  if (options.progress) options.progress("base geodesic: " + base_report.message);
  const TransportResult r = Transport(in.topology, base, in.shapes[2], material, options);
  std::vector<std::string> files;
  if (!s.ladder.out.empty()) {
    files = WritePathShapes(s.ladder.out, base, in.topology.faces, in.extension, "base");
    files.push_back(WriteShape(s.ladder.out, "transported", r.shape, in));
  }
  nlohmann::json summary = LadderJson(s.ladder, in, material, options, r, base.back());
  summary["num_rungs"] = s.rungs;
  summary["base_path_energy"] = base_report.path_energy;
  summary["base_seconds"] = base_report.seconds;
  summary["variation_energy"] = EnergyJson(ElasticEnergy(in.topology, in.shapes[0], in.shapes[2], material));
  summary["files"] = files;
  const bool converged = base_report.converged && r.converged;
  char text[400];
  std::snprintf(text, sizeof(text),
                "transported along %d rungs (K = %d, eps = %g): W[target, transported] %.12g (variation W %.12g), "
                "%.2f s (+ %.2f s base geodesic)\n%s\n",
                s.rungs, s.ladder.steps, s.ladder.epsilon, summary["transported_energy"]["total"].get<double>(),
                summary["variation_energy"]["total"].get<double>(), r.seconds, base_report.seconds, r.message.c_str());
  return Finish(s.ladder, "transport", summary, converged, base_report.converged ? r.message : base_report.message,
                text);
}

int RunCombine(const CombineSettings& settings) {
  CombineSettings s = settings;
  const bool example = s.shape.empty();
  if (example != s.first.empty() || example != s.second.empty())
    throw Error("give S, S1 and S2, or none (to run the shipped example)");
  InputShapes in = example ? LoadInputShapes({kPlate, kPlateBent}) : LoadInputShapes({s.shape, s.first, s.second});
  if (example) {
    in.shapes.push_back(PlateBump(in.shapes[0]));
    std::cerr << "shellspace: example: combine s = " << kPlate << ", s' = " << kPlateBent << ", s'' = "
              << kExampleVariation << "\n";
  }
  const Material material = s.ladder.material.ToMaterial();
  const TransportOptions options = ToOptions(s.ladder, in);
  struct Method {
    const char* name;
    CombineMethod method;
  };
  std::vector<Method> methods;
  for (const Method& m : {Method{"A", CombineMethod::kParallelogram}, Method{"B", CombineMethod::kSecondAlongFirst},
                          Method{"C", CombineMethod::kFirstAlongSecond}})
    if (s.method == "all" || s.method == m.name) methods.push_back(m);
  if (methods.empty()) throw Error("--method must be A, B, C or all, got " + s.method);
  nlohmann::json results = nlohmann::json::object();
  std::vector<Positions> shapes;
  std::string text, message;
  bool converged = true;
  for (const Method& m : methods) {
    if (options.progress) options.progress(std::string("method ") + m.name);
    const CombineResult r = Combine(in.topology, in.shapes[0], in.shapes[1], in.shapes[2], m.method, s.rungs,
                                    material, options);
    nlohmann::json j = LadderJson(s.ladder, in, material, options, r.transport, r.base.back());
    j["file"] = WriteShape(s.ladder.out, std::string("combined_") + m.name, r.transport.shape, in);
    j["energy_from_s"] = EnergyJson(ElasticEnergy(in.topology, in.shapes[0], r.transport.shape, material));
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
  const nlohmann::json summary = {{"methods", results}, {"num_rungs", s.rungs}, {"differences", differences},
                                  {"converged", converged}};
  return Finish(s.ladder, "combine", summary, converged, message, text);
}

int RunHolonomy(const HolonomySettings& settings) {
  HolonomySettings s = settings;
  const bool example = s.vertices[0].empty();
  for (const std::string& v : s.vertices)
    if (v.empty() != example) throw Error("give V0, V1, V2 and VARIATION, or none (to run the shipped example)");
  if (example != s.variation.empty()) throw Error("give V0, V1, V2 and VARIATION, or none (to run the shipped example)");
  InputShapes in = example ? LoadInputShapes({kPlate, kPlateBent, kPlateRolled})
                           : LoadInputShapes({s.vertices[0], s.vertices[1], s.vertices[2], s.variation});
  if (example) {
    for (int i : {1, 2}) in.shapes[i] = Blend(in.shapes[0], in.shapes[i], kExampleFraction);
    in.shapes.push_back(PlateBump(in.shapes[0]));
    std::cerr << "shellspace: example: holonomy around plate, " << kExampleFraction << " of the way to "
              << kPlateBent << " and to " << kPlateRolled << "; variation " << kExampleVariation << "\n";
  }
  const Material material = s.ladder.material.ToMaterial();
  const TransportOptions options = ToOptions(s.ladder, in);
  const HolonomyResult h = Holonomy(in.topology, {in.shapes[0], in.shapes[1], in.shapes[2]}, in.shapes[3],
                                    s.edge_steps, material, options);
  std::vector<std::string> files;
  if (!s.ladder.out.empty()) {
    files = WritePathShapes(s.ladder.out, h.loop, in.topology.faces, in.extension, "loop");
    files.push_back(WriteShape(s.ladder.out, "returned", h.returned, in));
  }
  nlohmann::json summary = LadderJson(s.ladder, in, material, options, h.transport, in.shapes[0]);
  summary["edge_steps"] = s.edge_steps;
  summary["holonomy_l2"] = h.distance;
  summary["variation_l2"] = h.variation_norm;
  summary["relative_holonomy"] = h.distance / h.variation_norm;
  summary["files"] = files;
  char text[300];
  std::snprintf(text, sizeof(text), "holonomy: L2 distance %.6e of a variation of L2 norm %.6e (relative %.3e), %.2f s\n%s\n",
                h.distance, h.variation_norm, h.distance / h.variation_norm, h.transport.seconds,
                h.transport.message.c_str());
  return Finish(s.ladder, "holonomy", summary, h.transport.converged, h.transport.message, text);
}

void RegisterTransportCommands(CLI::App* app) {
  {
    auto s = std::make_shared<TransportSettings>();
    CLI::App* command = app->add_subcommand(
        "transport",
        "Parallel transport (Schild's ladder): carries the variation BASE -> VARIATION along the N-step discrete "
        "geodesic BASE -> TARGET, one geodesic parallelogram per step. Writes DIR/transported.EXT (the shape at "
        "TARGET carrying it), DIR/base_*.EXT and summary.json. Without arguments: data/plate.obj -> "
        "data/plate_bent.obj carrying a sine bump of the plate.");
    command->add_option("BASE", s->base, "the shape the variation starts at (OBJ or PLY)");
    command->add_option("TARGET", s->target, "where to transport it to (same connectivity)");
    command->add_option("VARIATION", s->variation, "BASE deformed by the variation");
    command->add_option("--rungs,-N", s->rungs, "steps N of the geodesic BASE -> TARGET (one parallelogram each)")
        ->capture_default_str();
    AddLadderFlags(command, &s->ladder);
    command->callback([s]() {
      const int code = RunTransport(*s);
      if (code != 0) throw CommandFailed{code};
    });
  }
  {
    auto s = std::make_shared<CombineSettings>();
    CLI::App* command = app->add_subcommand(
        "combine",
        "Combine two variations S1 = s', S2 = s'' of S = s into s''' (paper Fig. 6): (A) one parallelogram, (B) "
        "transport (s, s'') along the geodesic s -> s', (C) transport (s, s') along s -> s''. Writes "
        "DIR/combined_{A,B,C}.EXT and summary.json. Without arguments: s = data/plate.obj, s' = "
        "data/plate_bent.obj, s'' = a sine bump of the plate.");
    command->add_option("S", s->shape, "the shape both variations start at");
    command->add_option("S1", s->first, "first variation s'");
    command->add_option("S2", s->second, "second variation s''");
    command->add_option("--method", s->method, "A, B, C or all")
        ->check(CLI::IsMember({"A", "B", "C", "all"}))
        ->capture_default_str();
    command->add_option("--rungs,-N", s->rungs, "steps of the geodesic transported along in (B) and (C)")
        ->capture_default_str();
    AddLadderFlags(command, &s->ladder);
    command->callback([s]() {
      const int code = RunCombine(*s);
      if (code != 0) throw CommandFailed{code};
    });
  }
  {
    auto s = std::make_shared<HolonomySettings>();
    CLI::App* command = app->add_subcommand(
        "holonomy",
        "Transport the variation V0 -> VARIATION around the geodesic triangle V0 -> V1 -> V2 -> V0 and report the "
        "L2(V0) distance (lumped areas, after rigid alignment when nothing is fixed) between the returned and the "
        "initial variation (paper Fig. 11). Writes DIR/loop_*.EXT, DIR/returned.EXT and summary.json. Without "
        "arguments: the plate, a quarter of the way to data/plate_bent.obj and to data/plate_rolled.obj, a sine "
        "bump as variation.");
    command->add_option("V0", s->vertices[0], "first vertex, where the variation starts");
    command->add_option("V1", s->vertices[1], "second vertex");
    command->add_option("V2", s->vertices[2], "third vertex");
    command->add_option("VARIATION", s->variation, "V0 deformed by the variation");
    command->add_option("--edge-steps", s->edge_steps, "steps of each edge geodesic (rungs per edge)")
        ->capture_default_str();
    AddLadderFlags(command, &s->ladder);
    command->callback([s]() {
      const int code = RunHolonomy(*s);
      if (code != 0) throw CommandFailed{code};
    });
  }
}

}  // namespace cli
}  // namespace shellspace
