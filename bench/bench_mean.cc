// The means of mean.h on the four faces of ../shared/data/faces (7118 vertices,
// eta = 1/3, the outer boundary loop fixed), next to what the speed targets
// compare them with:
//  - BM_ElasticAverage against BM_InterpolationNewtonIterationK2 (the time of one
//    Newton iteration of the neutral -> smile geodesic with K = 2: its solve's time
//    divided by its iterations);
//  - BM_GeodesicMean/K against BM_GeodesicsFromElasticAverage/K (the elastic average,
//    then the n geodesics s_i -> average one after another: what the joint solve
//    replaces).
// Counters: Newton iterations, the objective, EL residuals. Each benchmark runs its solve
// once per repetition (seconds-long solves; --benchmark_repetitions for statistics).
// Skips every benchmark when the faces are absent.
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "shellspace/interpolation.h"
#include "shellspace/mean.h"
#include "shellspace/shape.h"
#include "shellspace/vertex_selection.h"
#include "faces.h"

namespace shellspace {
namespace {

const Material kMaterial{1.0, 1.0, 1.0 / 3.0};

MeanOptions FacesMeanOptions(const BenchFaces& faces) {
  MeanOptions options;
  options.fixed.mask = faces.boundary;
  return options;
}

bool Skip(benchmark::State& state, const BenchFaces& faces) {
  if (faces.present) return false;
  state.SkipWithError("the faces are not in ../shared/data/faces");
  return true;
}

void BM_ElasticAverage(benchmark::State& state) {
  const BenchFaces& faces = LoadFaces();
  if (Skip(state, faces)) return;
  MeanReport report;
  for (auto _ : state) ElasticAverage(faces.topology, faces.shapes, kMaterial, FacesMeanOptions(faces), &report);
  state.counters["iterations"] = report.iterations;
  state.counters["objective"] = report.objective;
  state.counters["el_residual"] = report.el_residual;
  state.counters["converged"] = report.converged;
}
BENCHMARK(BM_ElasticAverage)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_InterpolationNewtonIterationK2(benchmark::State& state) {
  const BenchFaces& faces = LoadFaces();
  if (Skip(state, faces)) return;
  InterpolationOptions options;
  options.fixed.mask = faces.boundary;
  InterpolationReport report;
  for (auto _ : state) {
    Interpolate(faces.topology, faces.shapes[0], faces.shapes[1], 2, kMaterial, options, &report);
    state.SetIterationTime(report.seconds / std::max(1, report.iterations + report.coarse_iterations));
  }
  state.counters["iterations"] = report.iterations + report.coarse_iterations;
  state.counters["solve_seconds"] = report.seconds;
}
BENCHMARK(BM_InterpolationNewtonIterationK2)->Unit(benchmark::kSecond)->Iterations(1)->UseManualTime();

void BM_GeodesicMean(benchmark::State& state) {
  const BenchFaces& faces = LoadFaces();
  if (Skip(state, faces)) return;
  const int K = static_cast<int>(state.range(0));
  MeanReport report;
  for (auto _ : state) GeodesicMean(faces.topology, faces.shapes, K, kMaterial, FacesMeanOptions(faces), &report);
  state.counters["iterations"] = report.iterations;
  state.counters["average_iterations"] = report.elastic_average_iterations;
  state.counters["objective"] = report.objective;
  state.counters["el_residual"] = report.el_residual;
  state.counters["converged"] = report.converged;
}
BENCHMARK(BM_GeodesicMean)->Arg(4)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

void BM_GeodesicsFromElasticAverage(benchmark::State& state) {
  const BenchFaces& faces = LoadFaces();
  if (Skip(state, faces)) return;
  const int K = static_cast<int>(state.range(0));
  InterpolationOptions options;
  options.fixed.mask = faces.boundary;
  double objective = 0.0;
  int iterations = 0;
  for (auto _ : state) {
    const Positions average = ElasticAverage(faces.topology, faces.shapes, kMaterial, FacesMeanOptions(faces));
    objective = 0.0;
    iterations = 0;
    for (const Positions& s : faces.shapes) {
      InterpolationReport report;
      Interpolate(faces.topology, s, average, K, kMaterial, options, &report);
      objective += report.path_energy / faces.shapes.size();
      iterations += report.iterations + report.coarse_iterations;
    }
  }
  state.counters["iterations"] = iterations;
  state.counters["objective"] = objective;
}
BENCHMARK(BM_GeodesicsFromElasticAverage)->Arg(4)->Unit(benchmark::kSecond)->Iterations(1)->UseRealTime();

}  // namespace
}  // namespace shellspace

BENCHMARK_MAIN();
