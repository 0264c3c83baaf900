// One geodesic extrapolation step on the faces of ../shared/data/faces (7118
// vertices): s_0 = neutral, s_1 = s_0 + (smile - neutral) / 10, eta = 1e-3 / 3,
// mu = lambda = 1. Both solvers (Newton with UMFPACK's LU of the reduced mixed
// Hessian, and the Ceres least-squares formulation), without and with the boundary
// loop through vertex 6137 (the outer boundary, 145 vertices) fixed; then s_1 keeps
// s_0's boundary (fixed vertices never move). Newton also keeping its LU factorization
// (ExtrapolationOptions::reuse_factorization). Counters: Newton iterations, final residual, and the
// time split of the step (element evaluation vs linear algebra). Skips with a message
// when the faces are absent.
//
//   build/bench/bench_extrapolation [--benchmark_filter=...]
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "shellspace/extrapolation.h"
#include "shellspace/shape.h"
#include "shellspace/subdivision.h"
#include "shellspace/vertex_selection.h"

namespace shellspace {
namespace {

struct Scene {
  bool present = false;
  Topology topology;
  Positions s0, s1;
  std::vector<bool> boundary;
  Material material{1.0, 1.0, 1e-3 / 3.0};
};

const Scene& GetScene() {
  static const Scene scene = [] {
    Scene s;
    const std::string dir = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces/";
    if (!std::filesystem::exists(dir + "neutral.ply") || !std::filesystem::exists(dir + "smile.ply")) return s;
    const Shape neutral = LoadShape(dir + "neutral.ply");
    const Positions smile = LoadCompatiblePositions(dir + "smile.ply", neutral.topology);
    s.present = true;
    s.topology = neutral.topology;
    s.s0 = neutral.positions;
    s.s1 = s.s0 + (smile - s.s0) / 10.0;
    s.boundary = VertexMask(BoundaryVertices(s.topology, 6137), s.topology.num_vertices);
    std::cerr << "bench_extrapolation: faces, " << s.topology.num_vertices << " vertices, "
              << s.topology.num_faces() << " faces, " << s.topology.hinges.size() << " hinges\n";
    return s;
  }();
  return scene;
}

// How the outer boundary is treated.
enum class Boundary {
  kFree,
  kHeld,    // fixed, s_1 keeps s_0's boundary, s_2 keeps s_1's (FixedMotion::kHold)
  kLinear,  // fixed, s_1 = s_0 + fraction (smile - neutral) there too, s_2 continues
            // linearly (FixedMotion::kLinear, as interpolation moves fixed vertices)
};

struct Case {
  ExtrapolationSolver solver = ExtrapolationSolver::kQuasiNewton;
  bool reuse_factorization = false;
  Boundary boundary = Boundary::kFree;
  double fraction = 0.1;  // s_1 = s_0 + fraction (smile - neutral)
};

void ExtrapolationStep(benchmark::State& state, const Case& c) {
  const Scene& s = GetScene();
  if (!s.present) {
    state.SkipWithError("../shared/data/faces absent (neutral.ply, smile.ply): nothing to measure");
    return;
  }
  ExtrapolationOptions options;
  options.solver = c.solver;
  options.reuse_factorization = c.reuse_factorization;
  Positions s1 = s.s0 + c.fraction * (s.s1 - s.s0) / 0.1;
  if (c.boundary != Boundary::kFree) options.fixed.mask = s.boundary;
  if (c.boundary == Boundary::kLinear) options.fixed.motion = FixedMotion::kLinear;
  if (c.boundary == Boundary::kHeld)
    for (int v = 0; v < s.topology.num_vertices; ++v)
      if (s.boundary[v]) s1.row(v) = s.s0.row(v);
  ExtrapolationReport report;
  double seconds = 0, evaluation = 0, linear = 0;
  for (auto _ : state) {
    const Positions s2 = ExtrapolateStep(s.topology, s.s0, s1, s.material, options, &report);
    benchmark::DoNotOptimize(s2.data());
    seconds += report.seconds;
    evaluation += report.seconds_derivatives;
    linear += report.seconds_linear_solves;
  }
  const double n = static_cast<double>(state.iterations());
  state.counters["iterations"] = report.iterations;
  state.counters["factorizations"] = report.factorizations;
  state.counters["converged"] = report.converged;
  state.counters["residual"] = report.residual;
  state.counters["rel_residual"] = report.residual / report.initial_residual;
  state.counters["eval_s"] = evaluation / n;
  state.counters["linear_s"] = linear / n;
  state.counters["other_s"] = (seconds - evaluation - linear) / n;
  char history[4096] = "|F|:";
  for (double r : report.residual_history)
    std::snprintf(history + std::strlen(history), sizeof(history) - std::strlen(history), " %.2e", r);
  state.SetLabel(history);
}

// Free (no vertex fixed): the default quasi-Newton, Newton, Newton keeping its LU,
// Ceres.
void BM_StepQuasiNewton(benchmark::State& state) { ExtrapolationStep(state, {}); }
void BM_StepNewtonLU(benchmark::State& state) { ExtrapolationStep(state, {ExtrapolationSolver::kNewtonLU}); }
void BM_StepNewtonLUReuse(benchmark::State& state) {
  ExtrapolationStep(state, {ExtrapolationSolver::kNewtonLU, true});
}
void BM_StepCeres(benchmark::State& state) { ExtrapolationStep(state, {ExtrapolationSolver::kCeresLeastSquares}); }
// The outer boundary fixed and moving with the smile, continued linearly.
void BM_StepQuasiNewtonLinearBoundary(benchmark::State& state) {
  ExtrapolationStep(state, {ExtrapolationSolver::kQuasiNewton, false, Boundary::kLinear});
}
void BM_StepNewtonLULinearBoundary(benchmark::State& state) {
  ExtrapolationStep(state, {ExtrapolationSolver::kNewtonLU, false, Boundary::kLinear});
}
// The outer boundary held, s_1 = s_0 + (smile - neutral) / 10 away from it: the step
// is too large for the mask (the boundary stops while its neighbours move by up to
// ~0.5 along slivers; W[s_0, s_1] = 33 against 0.3 free) and Newton stalls; so also a
// third of that step.
void BM_StepNewtonLUHeldBoundary(benchmark::State& state) {
  ExtrapolationStep(state, {ExtrapolationSolver::kNewtonLU, false, Boundary::kHeld});
}
void BM_StepQuasiNewtonHeldBoundaryThirdStep(benchmark::State& state) {
  ExtrapolationStep(state, {ExtrapolationSolver::kQuasiNewton, false, Boundary::kHeld, 0.1 / 3});
}
void BM_StepNewtonLUHeldBoundaryThirdStep(benchmark::State& state) {
  ExtrapolationStep(state, {ExtrapolationSolver::kNewtonLU, false, Boundary::kHeld, 0.1 / 3});
}
void BM_StepNewtonLUReuseHeldBoundaryThirdStep(benchmark::State& state) {
  ExtrapolationStep(state, {ExtrapolationSolver::kNewtonLU, true, Boundary::kHeld, 0.1 / 3});
}
void BM_StepCeresHeldBoundaryThirdStep(benchmark::State& state) {
  ExtrapolationStep(state, {ExtrapolationSolver::kCeresLeastSquares, false, Boundary::kHeld, 0.1 / 3});
}

// Shooting 4 steps from the same pair: the steps share the system structure, the
// Cholesky's ordering and symbolic analysis. Reports the mean time per step.
void BM_ShootFourStepsQuasiNewton(benchmark::State& state) {
  const Scene& s = GetScene();
  if (!s.present) {
    state.SkipWithError("../shared/data/faces absent (neutral.ply, smile.ply): nothing to measure");
    return;
  }
  constexpr int kSteps = 4;
  ShootingReport report;
  double seconds = 0.0;
  for (auto _ : state) {
    const Path path = Shoot(s.topology, s.s0, s.s1, kSteps, s.material, ExtrapolationOptions(), &report);
    benchmark::DoNotOptimize(path.back().data());
    seconds += report.seconds;
  }
  int iterations = 0;
  for (const ShootingStep& step : report.steps) iterations += step.solve.iterations;
  state.counters["converged"] = report.converged;
  state.counters["steps"] = static_cast<double>(report.steps.size());
  state.counters["iterations_per_step"] = static_cast<double>(iterations) / kSteps;
  state.counters["seconds_per_step"] = seconds / static_cast<double>(state.iterations()) / kSteps;
}

// The counters and label of a shot: seconds per shot and, summed over the steps,
// iterations, factorizations and Krylov iterations; per step its solve and, with
// multiresolution, each coarse level's and where the input level's solve started.
void ReportShot(benchmark::State& state, const Topology& topology, const ShootingReport& report, double seconds) {
  int iterations = 0, factorizations = 0, krylov = 0;
  std::string label;
  for (const ShootingStep& step : report.steps) {
    iterations += step.solve.iterations;
    factorizations += step.solve.factorizations;
    krylov += step.solve.krylov_iterations;
    char line[400];
    std::snprintf(line, sizeof(line), "[%d it %d fact %d gmres %.3f s (eval %.3f linear %.3f)%s",
                  step.solve.iterations, step.solve.factorizations, step.solve.krylov_iterations, step.solve.seconds,
                  step.solve.seconds_derivatives, step.solve.seconds_linear_solves,
                  step.solve.fallback.empty() ? "" : (" " + step.solve.fallback).c_str());
    label += line;
    for (std::size_t l = 1; l < step.solve.levels.size(); ++l) {
      std::snprintf(line, sizeof(line), "; level %zu: %d vertices %d it %.3f s", l, step.solve.levels[l].vertices,
                    step.solve.levels[l].iterations, step.solve.levels[l].seconds);
      label += line;
    }
    if (!step.solve.levels.empty()) {
      std::snprintf(line, sizeof(line), "; start |F| %.2g, predictor's %.2g", step.solve.start_residual,
                    step.solve.initial_residual);
      label += line;
      label += step.solve.prolonged_start ? " (prolonged)" : "; " + step.solve.start_fallback;
    }
    if (step.solve.seconds_hierarchy > 0.0) {
      std::snprintf(line, sizeof(line), "; hierarchy %.3f s", step.solve.seconds_hierarchy);
      label += line;
    }
    label += "] ";
  }
  state.counters["vertices"] = topology.num_vertices;
  state.counters["converged"] = report.converged;
  state.counters["shot_s"] = seconds / static_cast<double>(state.iterations());
  state.counters["iterations"] = iterations;
  state.counters["factorizations"] = factorizations;
  state.counters["krylov_iterations"] = krylov;
  state.SetLabel(label);
}

// A shot with a large initial step on a shipped shape: data/cylinder.obj subdivided
// once (1-to-4 midpoints, 2112 vertices), s_1 = s_0 + fraction (cylinder_twisted -
// cylinder) with fraction = range(0) / 100, 3 steps, eta = 1e-3. The steps grow along
// the shot; the largest are beyond the quasi-Newton chord iteration's reach. Counters:
// ReportShot. With `levels`, state.range(1) is ExtrapolationOptions::levels (the
// cylinder is a midpoint subdivision: its second level is the exact coarse mesh);
// otherwise 1.
void BM_ShootLargeStep(benchmark::State& state, ExtrapolationSolver solver, HessianSource jacobian_source,
                       bool levels = false) {
  static const auto shipped = [] {
    const Shape cylinder = LoadShape(std::string(SHELLSPACE_DATA_DIR) + "/cylinder.obj");
    const Positions twisted =
        LoadCompatiblePositions(std::string(SHELLSPACE_DATA_DIR) + "/cylinder_twisted.obj", cylinder.topology);
    return SubdivideMidpoint(cylinder.topology, {cylinder.positions, twisted}, 1);
  }();
  const double fraction = state.range(0) / 100.0;
  const Positions& s0 = shipped.shapes[0];
  const Positions s1 = s0 + fraction * (shipped.shapes[1] - s0);
  ExtrapolationOptions options;
  options.solver = solver;
  options.jacobian_source = jacobian_source;
  options.levels = levels ? static_cast<int>(state.range(1)) : 1;
  const Material material{1.0, 1.0, 1e-3};
  ShootingReport report;
  double seconds = 0.0;
  for (auto _ : state) {
    const Path path = Shoot(shipped.topology, s0, s1, 3, material, options, &report);
    benchmark::DoNotOptimize(path.back().data());
    seconds += report.seconds;
  }
  ReportShot(state, shipped.topology, report, seconds);
}

// Multiresolution on a large mesh: the faces subdivided once (28273 vertices; the
// exact subdivision level of 7118 below), s_1 = s_0 + fraction (smile - neutral),
// fraction = range(0) / 100, eta = 1e-3 / 3, boundary free, 3 steps, levels =
// range(1). The rows alternate single level and multiresolution so that both see the
// same load.
void BM_ShootFacesSubdivided(benchmark::State& state) {
  static const auto faces = []() -> std::unique_ptr<SubdividedShapes> {
    const Scene& s = GetScene();
    if (!s.present) return nullptr;
    return std::make_unique<SubdividedShapes>(SubdivideMidpoint(s.topology, {s.s0, s.s0 + 10.0 * (s.s1 - s.s0)}, 1));
  }();
  if (!faces) {
    state.SkipWithError("../shared/data/faces absent (neutral.ply, smile.ply): nothing to measure");
    return;
  }
  const Positions& s0 = faces->shapes[0];
  const Positions s1 = s0 + state.range(0) / 100.0 * (faces->shapes[1] - s0);
  ExtrapolationOptions options;
  options.levels = static_cast<int>(state.range(1));
  ShootingReport report;
  double seconds = 0.0;
  for (auto _ : state) {
    const Path path = Shoot(faces->topology, s0, s1, 3, GetScene().material, options, &report);
    benchmark::DoNotOptimize(path.back().data());
    seconds += report.seconds;
  }
  ReportShot(state, faces->topology, report, seconds);
}

BENCHMARK_CAPTURE(BM_ShootLargeStep, quasi_newton, ExtrapolationSolver::kQuasiNewton, HessianSource::kHandDerived)
    ->Arg(10)->Arg(25)->Arg(30)->Arg(35)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_ShootLargeStep, quasi_newton_levels, ExtrapolationSolver::kQuasiNewton,
                  HessianSource::kHandDerived, true)
    ->Args({10, 1})->Args({10, 2})->Args({30, 1})->Args({30, 2})->Args({35, 1})->Args({35, 2})
    ->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_ShootLargeStep, quasi_newton_nested_jets, ExtrapolationSolver::kQuasiNewton,
                  HessianSource::kAutodiff)
    ->Arg(30)->Arg(35)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_ShootLargeStep, lu, ExtrapolationSolver::kNewtonLU, HessianSource::kHandDerived)
    ->Arg(10)->Arg(25)->Arg(30)->Arg(35)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK_CAPTURE(BM_ShootLargeStep, lu_nested_jets, ExtrapolationSolver::kNewtonLU, HessianSource::kAutodiff)
    ->Arg(30)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_ShootFacesSubdivided)
    ->Args({5, 1})->Args({5, 2})->Args({10, 1})->Args({10, 2})->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_StepQuasiNewton)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_ShootFourStepsQuasiNewton)->Unit(benchmark::kMillisecond)->Iterations(2);
BENCHMARK(BM_StepNewtonLU)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_StepNewtonLUReuse)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_StepCeres)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_StepQuasiNewtonLinearBoundary)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_StepNewtonLULinearBoundary)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_StepNewtonLUHeldBoundary)->Unit(benchmark::kMillisecond)->Iterations(1);
BENCHMARK(BM_StepQuasiNewtonHeldBoundaryThirdStep)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_StepNewtonLUHeldBoundaryThirdStep)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_StepNewtonLUReuseHeldBoundaryThirdStep)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_StepCeresHeldBoundaryThirdStep)->Unit(benchmark::kMillisecond)->Iterations(1);

}  // namespace
}  // namespace shellspace

BENCHMARK_MAIN();
