// shellspace interpolate A B --steps K: the discrete geodesic from A to B.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <memory>
#include <string>

#include "commands/commands.h"
#include "shellspace/interpolation.h"
#include "shellspace/path_io.h"

namespace shellspace {
namespace cli {
namespace {

// The example run without A and B: shipped meshes.
const std::string kExampleA = std::string(SHELLSPACE_DATA_DIR) + "/plate.obj";
const std::string kExampleB = std::string(SHELLSPACE_DATA_DIR) + "/plate_bent.obj";

struct InterpolateArgs {
  std::string a, b;
  int steps = 4;
  MaterialOptions material;
  std::string fixed, out;
  bool json = false, quiet = false, no_coarse_to_fine = false;
  std::string solver = "newton", hessian = "hand", linear_solver = "pcg", ordering = "auto", init = "linear";
  InterpolationOptions defaults;
};

template <typename T>
T Choice(const std::map<std::string, T>& choices, const std::string& value) {
  return choices.at(value);  // CLI11's IsMember check ran before
}

nlohmann::json Summary(const InterpolateArgs& args, const InputShapes& in, const Material& material,
                       const InterpolationReport& report, const std::vector<std::string>& files) {
  const int K = args.steps;
  nlohmann::json steps = nlohmann::json::array();
  for (const EnergySplit& w : report.steps) {
    // Dissipation of step k: K^2 W[s_{k-1}, s_k], constant along a geodesic.
    steps.push_back({{"membrane", K * K * w.membrane}, {"bending", K * K * w.bending}, {"total", K * K * w.total}});
  }
  return {{"steps_K", K},
          {"path_energy", report.path_energy},
          {"length", report.length},
          {"steps", steps},
          {"converged", report.converged},
          {"message", report.message},
          {"iterations", report.iterations},
          {"el_residual", report.el_residual},
          {"initial_el_residual", report.initial_el_residual},
          {"seconds", report.seconds},
          {"seconds_split",
           {{"derivatives", report.seconds_derivatives},
            {"linear_solves", report.seconds_linear_solves},
            {"line_search", report.seconds_line_search}}},
          {"coarse_iterations", report.coarse_iterations},
          {"peak_memory_mb", PeakMemoryMegabytes()},
          {"vertices", in.topology.num_vertices},
          {"faces", in.topology.num_faces()},
          {"fixed_vertices", std::count(args.defaults.fixed.begin(), args.defaults.fixed.end(), true)},
          {"material", {{"mu", material.mu}, {"lambda", material.lambda}, {"bending_weight", material.bending_weight}}},
          {"solver", args.solver},
          {"files", files}};
}

int RunInterpolate(InterpolateArgs args) {
  if (args.a.empty() != args.b.empty()) throw Error("give both A and B, or neither (to run the shipped example)");
  if (args.a.empty()) {
    args.a = kExampleA;
    args.b = kExampleB;
    std::cerr << "shellspace: example: interpolate " << args.a << " " << args.b << " --steps " << args.steps << "\n";
  }
  if (args.steps < 1) throw Error("--steps must be >= 1, got " + std::to_string(args.steps));
  const Material material = args.material.ToMaterial();
  const InputShapes in = LoadInputShapes({args.a, args.b});
  InterpolationOptions options = args.defaults;
  options.fixed = LoadFixedMask(args.fixed, in.topology.num_vertices);
  args.defaults.fixed = options.fixed;
  options.solver = Choice<InterpolationSolver>(
      {{"newton", InterpolationSolver::kNewton}, {"ceres", InterpolationSolver::kCeresTrustRegion}}, args.solver);
  options.hessian = Choice<HessianSource>({{"hand", HessianSource::kHandDerived}, {"autodiff", HessianSource::kAutodiff}},
                                          args.hessian);
  options.linear_solver = Choice<NewtonLinearSolver>(
      {{"pcg", NewtonLinearSolver::kBlockPcg}, {"cholesky", NewtonLinearSolver::kCholesky}}, args.linear_solver);
  options.ordering = Choice<FillOrdering>({{"auto", FillOrdering::kAutomatic},
                                           {"amd", FillOrdering::kAmd},
                                           {"metis", FillOrdering::kMetis},
                                           {"nesdis", FillOrdering::kNestedDissection}},
                                          args.ordering);
  options.initial_path =
      Choice<InitialPath>({{"linear", InitialPath::kLinear}, {"paper", InitialPath::kPaperScheme}}, args.init);
  options.coarse_to_fine = !args.no_coarse_to_fine;
  options.progress = ProgressPrinter(args.quiet || args.json);
  InterpolationReport report;
  const Path path = Interpolate(in.topology, in.shapes[0], in.shapes[1], args.steps, material, options, &report);
  std::vector<std::string> files;
  if (!args.out.empty()) files = WritePathShapes(args.out, path, in.topology.faces, in.extension);
  const nlohmann::json summary = Summary(args, in, material, report, files);
  if (!args.out.empty()) WriteSummary(args.out, summary);
  if (args.json) {
    std::cout << summary.dump() << "\n";
  } else {
    std::printf("path energy %.12g, length %.12g, %d iterations, EL residual %.3g, %.2f s\n", report.path_energy,
                report.length, report.iterations, report.el_residual, report.seconds);
    std::printf("%s\n", report.message.c_str());
    std::printf("step  dissipation K^2 W: membrane          bending            total\n");
    for (size_t k = 0; k < report.steps.size(); ++k) {
      const double K2 = double(args.steps) * args.steps;
      std::printf("%4zu  %24.12g %18.12g %18.12g\n", k + 1, K2 * report.steps[k].membrane, K2 * report.steps[k].bending,
                  K2 * report.steps[k].total);
    }
    if (!args.out.empty()) std::printf("wrote %zu shapes and summary.json to %s\n", files.size(), args.out.c_str());
  }
  if (!report.converged) {
    std::cerr << "shellspace: error: interpolation did not converge: " << report.message << "\n";
    return 3;
  }
  return 0;
}

}  // namespace

void RegisterInterpolateCommand(CLI::App* app) {
  auto args = std::make_shared<InterpolateArgs>();
  CLI::App* command = app->add_subcommand(
      "interpolate",
      "Discrete geodesic from A to B: minimizes K sum_k W[s_{k-1}, s_k] over the K - 1 inner shapes. Without A "
      "and B: data/plate.obj to data/plate_bent.obj.");
  command->add_option("A", args->a, "start shape s_0 (OBJ or PLY)");
  command->add_option("B", args->b, "end shape s_K, same connectivity");
  command->add_option("--steps,-K", args->steps, "number of steps K (K + 1 shapes)")->capture_default_str();
  args->material.AddTo(command);
  command->add_option("--fixed", args->fixed,
                      "file of zero-based vertex indices held in every shape at their linear blend of A and B");
  command->add_option("--out", args->out, "write DIR/shape_00.EXT .. shape_K.EXT and DIR/summary.json");
  command->add_flag("--json", args->json, "print the summary as one JSON object (and no progress)");
  command->add_flag("--quiet", args->quiet, "no per-iteration progress on stderr");
  command->add_option("--solver", args->solver, "newton (exact Newton) or ceres (trust region, Gauss-Newton)")
      ->check(CLI::IsMember({"newton", "ceres"}))
      ->capture_default_str();
  command->add_option("--hessian", args->hessian, "Newton's Hessian: hand (hand-derived) or autodiff (nested Jets)")
      ->check(CLI::IsMember({"hand", "autodiff"}))
      ->capture_default_str();
  command->add_option("--linear-solver", args->linear_solver,
                      "Newton's linear solver: pcg (CG, per-shape Cholesky preconditioner) or cholesky")
      ->check(CLI::IsMember({"pcg", "cholesky"}))
      ->capture_default_str();
  command->add_option("--ordering", args->ordering, "fill-reducing ordering: auto, amd, metis, nesdis")
      ->check(CLI::IsMember({"auto", "amd", "metis", "nesdis"}))
      ->capture_default_str();
  command->add_option("--init", args->init, "initial path: linear (blend) or paper (A..A,B + Gauss-Seidel)")
      ->check(CLI::IsMember({"linear", "paper"}))
      ->capture_default_str();
  command->add_flag("--no-coarse-to-fine", args->no_coarse_to_fine, "do not solve with K/2 steps first");
  command->add_option("--continuation", args->defaults.continuation_levels,
                      "levels of continuation in the bending weight (-1: automatic from eta / edge length^2)")
      ->check(CLI::Range(-1, 12))
      ->capture_default_str();
  command->add_option("--tolerance", args->defaults.relative_tolerance,
                      "stop at EL residual <= this x EL residual of the linear blend")
      ->capture_default_str();
  command->add_option("--absolute-tolerance", args->defaults.absolute_tolerance, "absolute floor of the EL tolerance")
      ->capture_default_str();
  command->add_option("--max-iterations", args->defaults.max_iterations, "per solve")->capture_default_str();
  command->add_option("--threads", args->defaults.num_threads, "threads for derivatives and Ceres")
      ->capture_default_str();
  command->callback([args]() {
    const int code = RunInterpolate(*args);
    if (code != 0) throw CommandFailed{code};
  });
}

}  // namespace cli
}  // namespace shellspace
