// The key-frame spline of spline.h on the four faces of ../shared/data/faces (neutral,
// smile, disgust, surprise as key frames, eta = 1/3, 4 steps per segment, the outer
// boundary loop fixed) next to the piecewise geodesic through them that initializes
// it (the three 4-step geodesics, one after another): the speed target is the spline
// within 10 times the piecewise geodesic's time.
// Counters: iterations, CG iterations of their directions, evaluations of F, Newton
// iterations of the midpoints, F of the spline and of the piecewise geodesic, the
// reduced gradient, the seconds of the initialization and of the iterations' parts.
// Each benchmark runs its solve once per repetition; skips when the faces are absent.
#include <benchmark/benchmark.h>

#include "shellspace/interpolation.h"
#include "shellspace/spline.h"
#include "faces.h"

namespace shellspace {
namespace {

const Material kMaterial{1.0, 1.0, 1.0 / 3.0};
constexpr int kStepsPerSegment = 4;

bool Skip(benchmark::State& state, const BenchFaces& faces) {
  if (faces.present) return false;
  state.SkipWithError("the faces are not in ../shared/data/faces");
  return true;
}

void BM_PiecewiseGeodesic(benchmark::State& state) {
  const BenchFaces& faces = LoadFaces();
  if (Skip(state, faces)) return;
  InterpolationOptions options;
  options.fixed.mask = faces.boundary;
  options.relative_tolerance = SplineOptions().geodesic_relative_tolerance;
  int iterations = 0;
  for (auto _ : state) {
    for (int i = 0; i + 1 < static_cast<int>(faces.shapes.size()); ++i) {
      InterpolationReport report;
      Interpolate(faces.topology, faces.shapes[i], faces.shapes[i + 1], kStepsPerSegment, kMaterial, options,
                  &report);
      iterations += report.iterations + report.coarse_iterations;
    }
  }
  state.counters["iterations"] = iterations;
}
BENCHMARK(BM_PiecewiseGeodesic)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_Spline(benchmark::State& state) {
  const BenchFaces& faces = LoadFaces();
  if (Skip(state, faces)) return;
  SplineOptions options;
  options.fixed.mask = faces.boundary;
  SplineReport report;
  const int K = kStepsPerSegment * (static_cast<int>(faces.shapes.size()) - 1);
  for (auto _ : state)
    Spline(faces.topology, EvenlySpacedKeyFrames(faces.shapes, kStepsPerSegment), K, kMaterial, options, &report);
  state.counters["iterations"] = report.iterations;
  state.counters["cg_iterations"] = report.cg_iterations;
  state.counters["evaluations"] = report.evaluations;
  state.counters["midpoint_iterations"] = report.midpoint_iterations;
  state.counters["spline_energy"] = report.spline_energy;
  state.counters["piecewise_energy"] = report.piecewise_spline_energy;
  state.counters["residual"] = report.residual;
  state.counters["converged"] = report.converged;
  state.counters["initialization_s"] = report.seconds_initialization;
  state.counters["direction_s"] = report.seconds_direction;
  state.counters["line_search_s"] = report.seconds_line_search;
  state.counters["gradient_s"] = report.seconds_gradient;
}
BENCHMARK(BM_Spline)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace shellspace

BENCHMARK_MAIN();
