// shellspace extrapolate S0 S1 --steps N: shoots a discrete geodesic from the pair
// (s_0, s_1) by N extrapolation steps and reports the energy of every step.
#include <algorithm>
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "commands/commands.h"
#include "shellspace/extrapolation.h"
#include "shellspace/path_io.h"

namespace shellspace {
namespace cli {
namespace {

// The example run without S0 and S1: s_0 = the shipped flat hexagon, s_1 a tenth of
// the way (linear blend) to the shipped bump; 9 steps then reach about the bump.
const std::string kExampleS0 = std::string(SHELLSPACE_DATA_DIR) + "/hexagon.obj";
const std::string kExampleTarget = std::string(SHELLSPACE_DATA_DIR) + "/hexagon_bump.obj";
constexpr double kExampleFraction = 0.1;

struct ExtrapolateArgs {
  std::string s0, s1;
  int steps = 9;
  MaterialOptions material;
  std::string fixed, out;
  bool json = false, quiet = false, reuse_factorization = false;
  std::string solver = "lu";
  ExtrapolationOptions defaults;
};

nlohmann::json Summary(const ExtrapolateArgs& args, const InputShapes& in, const Material& material,
                       const ExtrapolationOptions& options, const ShootingReport& report,
                       const std::vector<std::string>& files) {
  nlohmann::json steps = nlohmann::json::array();
  for (const ShootingStep& step : report.steps) {
    steps.push_back({{"shape", step.shape},
                     {"membrane", step.energy.membrane},
                     {"bending", step.energy.bending},
                     {"total", step.energy.total},
                     {"iterations", step.solve.iterations},
                     {"factorizations", step.solve.factorizations},
                     {"residual", step.solve.residual},
                     {"initial_residual", step.solve.initial_residual},
                     {"tolerance", step.solve.tolerance},
                     {"converged", step.solve.converged},
                     {"seconds", step.solve.seconds},
                     {"seconds_split",
                      {{"evaluation", step.solve.evaluation_seconds},
                       {"linear_solver", step.solve.linear_solver_seconds}}}});
  }
  return {{"steps", steps},
          {"initial", EnergyJson(report.initial_energy)},
          {"converged", report.converged},
          {"message", report.message},
          {"seconds", report.seconds},
          {"peak_memory_mb", PeakMemoryMegabytes()},
          {"vertices", in.topology.num_vertices},
          {"faces", in.topology.num_faces()},
          {"fixed_vertices", std::count(options.fixed.begin(), options.fixed.end(), true)},
          {"material", {{"mu", material.mu}, {"lambda", material.lambda}, {"bending_weight", material.bending_weight}}},
          {"solver", args.solver},
          {"reuse_factorization", options.reuse_factorization},
          {"files", files}};
}

int RunExtrapolate(const ExtrapolateArgs& args) {
  if (args.s0.empty() != args.s1.empty()) throw Error("give both S0 and S1, or neither (to run the shipped example)");
  if (args.steps < 1) throw Error("--steps must be >= 1, got " + std::to_string(args.steps));
  const Material material = args.material.ToMaterial();
  InputShapes in;
  if (args.s0.empty()) {
    in = LoadInputShapes({kExampleS0, kExampleTarget});
    in.shapes[1] = in.shapes[0] + kExampleFraction * (in.shapes[1] - in.shapes[0]);
    std::cerr << "shellspace: example: s_0 = " << kExampleS0 << ", s_1 = s_0 + " << kExampleFraction << " ("
              << kExampleTarget << " - s_0), --steps " << args.steps << "\n";
  } else {
    in = LoadInputShapes({args.s0, args.s1});
  }

  ExtrapolationOptions options = args.defaults;
  options.solver = args.solver == "ceres" ? ExtrapolationSolver::kCeresLeastSquares : ExtrapolationSolver::kNewtonLU;
  options.reuse_factorization = args.reuse_factorization;
  options.fixed = LoadFixedMask(args.fixed, in.topology.num_vertices);
  options.progress = ProgressPrinter(args.quiet || args.json);
  ShootingReport report;
  const Path path = Shoot(in.topology, in.shapes[0], in.shapes[1], args.steps, material, options, &report);

  std::vector<std::string> files;
  if (!args.out.empty()) files = WritePathShapes(args.out, path, in.topology.faces, in.extension);
  const nlohmann::json summary = Summary(args, in, material, options, report, files);
  if (!args.out.empty()) WriteSummary(args.out, summary);
  if (args.json) {
    std::cout << summary.dump() << "\n";
  } else {
    std::printf("%5s %18s %18s %6s %10s %8s\n", "step", "W membrane", "W bending", "iters", "residual", "seconds");
    std::printf("%5s %18.12g %18.12g %6s %10s %8s\n", "s_1", report.initial_energy.membrane,
                report.initial_energy.bending, "-", "-", "-");
    for (const ShootingStep& step : report.steps)
      std::printf("%5s %18.12g %18.12g %6d %10.3g %8.3f\n", ("s_" + std::to_string(step.shape)).c_str(),
                  step.energy.membrane, step.energy.bending, step.solve.iterations, step.solve.residual,
                  step.solve.seconds);
    std::printf("%s, %.2f s\n", report.message.c_str(), report.seconds);
    if (!args.out.empty()) std::printf("wrote %zu shapes and summary.json to %s\n", files.size(), args.out.c_str());
  }
  if (!report.converged) {
    std::cerr << "shellspace: error: extrapolation did not converge: " << report.message << "\n";
    return 3;
  }
  return 0;
}

}  // namespace

void RegisterExtrapolateCommand(CLI::App* app) {
  auto args = std::make_shared<ExtrapolateArgs>();
  CLI::App* command = app->add_subcommand(
      "extrapolate",
      "Shoot a discrete geodesic from (S0, S1): N extrapolation steps, each solving d2 W[s_{k-1}, s_k] + "
      "d1 W[s_k, s_{k+1}] = 0 for s_{k+1}, give s_2 .. s_{N+1}. Reports per step W[s_{k-1}, s_k] (membrane and "
      "eta * bending; the dissipation is this over tau^2), iterations, the residual max-norm and the time. "
      "Without S0 and S1: s_0 = data/hexagon.obj, s_1 = s_0 + 0.1 (data/hexagon_bump.obj - s_0), N = 9.");
  command->add_option("S0", args->s0, "first shape s_0 (OBJ or PLY)");
  command->add_option("S1", args->s1, "second shape s_1, same connectivity (s_1 - s_0 is the first step)");
  command->add_option("--steps,-N", args->steps, "number of extrapolation steps N (writes s_0 .. s_{N+1})")
      ->capture_default_str();
  args->material.AddTo(command);
  command->add_option("--fixed", args->fixed,
                      "file of zero-based vertex indices that keep their position of s_1 in every later shape");
  command->add_option("--out", args->out,
                      "write DIR/shape_00.EXT .. shape_{N+1}.EXT (format of S0) and DIR/summary.json");
  command->add_flag("--json", args->json,
                    "print the summary as one JSON object (and no progress): steps [{shape, membrane, bending, total, "
                    "iterations, residual, seconds, ...}], initial {membrane, bending, total}, converged, ...");
  command->add_flag("--quiet", args->quiet, "no per-step progress on stderr");
  command->add_option("--solver", args->solver,
                      "lu: Newton with UMFPACK's sparse LU of the reduced Jacobian; ceres: the least-squares "
                      "formulation solved by Ceres (Gauss-Newton on the normal equations, slower)")
      ->check(CLI::IsMember({"lu", "ceres"}))
      ->capture_default_str();
  command->add_flag("--reuse-factorization", args->reuse_factorization,
                    "lu: keep the LU while that is cheaper (chord steps; linear convergence, fewer factorizations)");
  command->add_option("--tolerance", args->defaults.relative_tolerance,
                      "stop at |F|_inf <= max(this x |F(predictor)|_inf, absolute tolerance, rounding floor)")
      ->capture_default_str();
  command->add_option("--absolute-tolerance", args->defaults.absolute_tolerance, "in F's units (mu * length)")
      ->capture_default_str();
  command->add_option("--max-iterations", args->defaults.max_iterations, "per step")->capture_default_str();
  command->add_option("--threads", args->defaults.num_threads, "threads for the element evaluation and Ceres")
      ->capture_default_str();
  command->callback([args]() {
    const int code = RunExtrapolate(*args);
    if (code != 0) throw CommandFailed{code};
  });
}

}  // namespace cli
}  // namespace shellspace
