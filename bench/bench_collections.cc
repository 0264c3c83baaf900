// Operations on shape collections, on the four faces of ../shared/data/faces (neutral,
// smile, disgust, surprise; 7118 vertices, eta = 1/3, the outer boundary loop fixed),
// one section per operation. Skips (with a message) where the faces are absent. Each
// measurement is one whole computation (Iterations(1)), wall clock, with the CPU time of
// the whole process next to it; repeat them with --benchmark_repetitions=N on a shared
// machine, and compare ratios.
//
//   build/bench/bench_collections [--benchmark_filter=...] [--benchmark_repetitions=N]
//
// Distance matrix (shellspace/distances.h), K = 4, the 6 pairs i < j:
//  - DistanceMatrix/workers:W/threads:T: ComputeDistanceMatrix with W workers of T
//    solver threads each (2 x 1 is the default on 2 cores).
//  - DistanceMatrixAgainstPairs: the 6 pairs one after another as single Interpolate
//    calls, with 1 thread and with Interpolate's default threads, then the default matrix;
//    counters `pairs_sum_1` and `pairs_sum` (seconds), `matrix` (seconds), `ratio` =
//    matrix / (pairs_sum_1 / cores), the matrix's time against a perfect division of
//    the single-threaded solves among the cores, and `ratio_default` = matrix /
//    pairs_sum, against interpolating every pair one by one with the defaults.
//
// Principal geodesic analysis (shellspace/pga.h), K = 4:
//  - PgaLeaveOneOutProjection: for each face, the model of the other three at their
//    geodesic mean, and the left-out face projected onto its two modes.
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "shellspace/distances.h"
#include "shellspace/interpolation.h"
#include "shellspace/pga.h"
#include "faces.h"

namespace shellspace {
namespace {

const Material kMaterial{1.0, 1.0, 1.0 / 3.0};

bool SkipWithoutFaces(benchmark::State& state) {
  if (LoadFaces().present) return false;
  state.SkipWithError("../shared/data/faces absent, nothing to measure");
  return true;
}

// ---------------------------------------------------------------- distance matrix

constexpr int kDistanceSteps = 4;

DistanceMatrixOptions DistanceOptions(int workers, int threads) {
  DistanceMatrixOptions options;
  options.num_steps = kDistanceSteps;
  options.num_workers = workers;
  options.interpolation.num_threads = threads;
  options.interpolation.fixed.mask = LoadFaces().boundary;
  return options;
}

void ReportMatrix(benchmark::State& state, const DistanceMatrix& d) {
  state.counters["workers"] = d.num_workers;
  state.counters["converged"] = d.converged;
  double iterations = 0;
  for (const DistancePair& p : d.pairs) iterations += p.iterations + p.coarse_iterations;
  state.counters["newton_iterations"] = iterations;
  state.counters["E_01"] = d.energies(0, 1);
}

void BM_DistanceMatrix(benchmark::State& state) {
  if (SkipWithoutFaces(state)) return;
  const BenchFaces& f = LoadFaces();
  const DistanceMatrixOptions options = DistanceOptions(static_cast<int>(state.range(0)), static_cast<int>(state.range(1)));
  DistanceMatrix d;
  for (auto _ : state) d = ComputeDistanceMatrix(f.topology, f.shapes, kMaterial, options);
  ReportMatrix(state, d);
}
BENCHMARK(BM_DistanceMatrix)
    ->ArgNames({"workers", "threads"})
    ->Args({1, 2})
    ->Args({2, 1})
    ->Args({1, 1})
    ->Iterations(1)
    ->UseRealTime()
    ->MeasureProcessCPUTime()
    ->Unit(benchmark::kSecond);

void BM_DistanceMatrixAgainstPairs(benchmark::State& state) {
  if (SkipWithoutFaces(state)) return;
  const BenchFaces& f = LoadFaces();
  const DistanceMatrixOptions options = DistanceOptions(DistanceMatrixOptions::kAutomatic, 1);
  // The pairs one after another, each a fresh Interpolate with `threads` threads.
  auto pairs_sum = [&f, &options](int threads) {
    InterpolationOptions single = options.interpolation;
    single.num_threads = threads;
    double sum = 0.0;
    for (size_t i = 0; i < f.shapes.size(); ++i) {
      for (size_t j = i + 1; j < f.shapes.size(); ++j) {
        InterpolationReport r;
        Interpolate(f.topology, f.shapes[i], f.shapes[j], kDistanceSteps, kMaterial, single, &r);
        sum += r.seconds;
      }
    }
    return sum;
  };
  double sum_1 = 0.0, sum_default = 0.0;
  DistanceMatrix d;
  for (auto _ : state) {
    sum_1 = pairs_sum(1);
    sum_default = pairs_sum(InterpolationOptions().num_threads);
    d = ComputeDistanceMatrix(f.topology, f.shapes, kMaterial, options);
  }
  const int cores = DefaultNumThreads();
  state.counters["pairs_sum_1"] = sum_1;
  state.counters["pairs_sum"] = sum_default;
  state.counters["matrix"] = d.seconds;
  state.counters["cores"] = cores;
  state.counters["ratio"] = d.seconds / (sum_1 / cores);
  state.counters["ratio_default"] = d.seconds / sum_default;
  ReportMatrix(state, d);
}
BENCHMARK(BM_DistanceMatrixAgainstPairs)->Iterations(1)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kSecond);

// ---------------------------------------------------------------- principal geodesic analysis

// PGA with projection of each face left out: for each of the four faces, the model of the
// other three at their geodesic mean (K = 4, warm-started logarithms, 2 modes), then the
// left-out face projected onto both modes. Counters: mean W[s, r] of the projections,
// the Newton iterations of the means and of the logarithms, and converged.
void BM_PgaLeaveOneOutProjection(benchmark::State& state) {
  if (SkipWithoutFaces(state)) return;
  const BenchFaces& f = LoadFaces();
  GeodesicPgaOptions options;
  options.pga.num_steps = kDistanceSteps;
  options.pga.fixed.mask = f.boundary;
  double error = 0.0, mean_iterations = 0.0, log_iterations = 0.0;
  bool converged = true;
  for (auto _ : state) {
    error = mean_iterations = log_iterations = 0.0;
    converged = true;
    for (std::size_t out = 0; out < f.shapes.size(); ++out) {
      std::vector<Positions> training;
      for (std::size_t i = 0; i < f.shapes.size(); ++i)
        if (i != out) training.push_back(f.shapes[i]);
      const GeodesicPgaResult pga = GeodesicPga(f.topology, training, kMaterial, options);
      const Projection projection = Project(f.topology, pga.model, f.shapes[out], pga.model.num_modes(),
                                            options.pga.interpolation, options.pga.extrapolation);
      error += projection.error / f.shapes.size();
      mean_iterations += pga.mean_report.iterations + pga.mean_report.coarse_iterations +
                         pga.mean_report.elastic_average_iterations;
      for (const LogarithmInfo& log : pga.report.logarithms) log_iterations += log.iterations + log.coarse_iterations;
      converged = converged && pga.converged && projection.converged;
    }
  }
  state.counters["error_W"] = error;
  state.counters["mean_iterations"] = mean_iterations;
  state.counters["log_iterations"] = log_iterations;
  state.counters["converged"] = converged;
}
BENCHMARK(BM_PgaLeaveOneOutProjection)->Iterations(1)->UseRealTime()->MeasureProcessCPUTime()->Unit(benchmark::kSecond);

}  // namespace
}  // namespace shellspace

BENCHMARK_MAIN();
