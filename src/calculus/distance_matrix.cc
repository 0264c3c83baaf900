#include "shellspace/distances.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>

#include "calculus/interpolation_cache.h"
#include "calculus/item_fingerprint.h"
#include "core/bytes.h"
#include "core/item_runner.h"
#include "core/parallel.h"
#include "linalg/serial_threads.h"
#include "solvers/path_newton.h"

namespace shellspace {
namespace {

using internal::Clock;
using internal::SecondsSince;

void CheckInput(const Topology& topology, const std::vector<Positions>& shapes, const DistanceMatrixOptions& options) {
  if (shapes.size() < 2)
    throw Error("distances: need at least 2 shapes, got " + std::to_string(shapes.size()));
  for (size_t i = 0; i < shapes.size(); ++i) {
    if (shapes[i].rows() != topology.num_vertices)
      throw Error("distances: shape " + std::to_string(i) + " has " + std::to_string(shapes[i].rows()) +
                  " vertices, the topology " + std::to_string(topology.num_vertices));
    if (!shapes[i].allFinite()) throw Error("distances: shape " + std::to_string(i) + " has non-finite coordinates");
  }
  if (options.num_steps < 1)
    throw Error("distances: the number of steps K must be >= 1, got " + std::to_string(options.num_steps));
  if (options.num_workers < 0)
    throw Error("distances: num_workers must be >= 0 (0: automatic), got " + std::to_string(options.num_workers));
  options.interpolation.fixed.Validate(topology.num_vertices, "distances");
  if (options.interpolation.num_threads < 1)
    throw Error("distances: interpolation.num_threads must be >= 1, got " +
                std::to_string(options.interpolation.num_threads));
}

// The pairs to solve, in the order DistanceMatrix::pairs lists them.
std::vector<DistancePair> PairsToSolve(int n, bool both_directions) {
  std::vector<DistancePair> pairs;
  for (int i = 0; i < n; ++i) {
    for (int j = i + 1; j < n; ++j) {
      pairs.push_back({});
      pairs.back().from = i, pairs.back().to = j;
      if (!both_directions) continue;
      pairs.push_back({});
      pairs.back().from = j, pairs.back().to = i;
    }
  }
  return pairs;
}

// "I -> J, E ENERGY, N iterations[, NOT CONVERGED]".
std::string PairDetail(const DistancePair& p) {
  char detail[160];
  std::snprintf(detail, sizeof(detail), "%d -> %d, E %.9g, %d iterations%s", p.from, p.to, p.energy, p.iterations,
                p.converged ? "" : ", NOT CONVERGED");
  return detail;
}

// A solved pair as an item record (shellspace/item_source.h).
std::string EncodePair(const DistancePair& p) {
  internal::ByteWriter out;
  out.Put<int32_t>(p.from).Put<int32_t>(p.to).Put(p.converged).Put(p.termination).PutString(p.message);
  out.Put<int32_t>(p.iterations).Put<int32_t>(p.coarse_iterations);
  out.Put(p.el_residual).Put(p.energy).Put(p.distance).Put(p.length).Put(p.seconds);
  return out.Take();
}

// The record of pair `expected` (its from and to checked).
DistancePair DecodePair(const std::string& record, const DistancePair& expected) {
  internal::ByteReader in(record, "distances");
  DistancePair p;
  p.from = in.Get<int32_t>(), p.to = in.Get<int32_t>();
  p.converged = in.GetBool();
  p.termination = in.Get<Termination>();
  p.message = in.GetString();
  p.iterations = in.Get<int32_t>(), p.coarse_iterations = in.Get<int32_t>();
  p.el_residual = in.Get<double>(), p.energy = in.Get<double>(), p.distance = in.Get<double>();
  p.length = in.Get<double>(), p.seconds = in.Get<double>();
  if (!in.at_end() || p.from != expected.from || p.to != expected.to)
    throw Error("distances: the record of pair " + std::to_string(expected.from) + " -> " +
                std::to_string(expected.to) + " holds another pair");
  return p;
}

ItemFingerprint Fingerprint(const std::vector<Positions>& shapes, const Material& material,
                            const DistanceMatrixOptions& options) {
  internal::ByteWriter inputs, settings;
  internal::PutShapes(shapes, &inputs);
  inputs.PutMask(options.interpolation.fixed.mask);
  settings.Put<int32_t>(options.num_steps).Put(options.both_directions);
  internal::PutMaterial(material, &settings);
  internal::PutGeodesicSettings(options.interpolation, &settings);
  return {internal::Fnv1a(inputs.bytes()), internal::Fnv1a(settings.bytes())};
}

void FillMatrices(int n, bool both_directions, DistanceMatrix* result) {
  result->energies = result->distances = result->lengths = Eigen::MatrixXd::Zero(n, n);
  result->converged = true;
  for (const DistancePair& p : result->pairs) {
    result->converged = result->converged && p.converged;
    auto set = [&p, result](int i, int j) {
      result->energies(i, j) = p.energy;
      result->distances(i, j) = p.distance;
      result->lengths(i, j) = p.length;
    };
    set(p.from, p.to);
    if (!both_directions) set(p.to, p.from);  // the one geodesic of the pair
  }
  if (!both_directions) return;
  const double largest = result->energies.maxCoeff();
  result->pair_asymmetry = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      const double difference = std::abs(result->energies(i, j) - result->energies(j, i));
      const double pair_largest = std::max(result->energies(i, j), result->energies(j, i));
      if (pair_largest > 0.0) result->pair_asymmetry(i, j) = difference / pair_largest;
      if (largest > 0.0) result->asymmetry = std::max(result->asymmetry, difference / largest);
    }
  }
}

}  // namespace

DistanceMatrix ComputeDistanceMatrix(const Topology& topology, const std::vector<Positions>& shapes,
                                     const Material& material, const DistanceMatrixOptions& options) {
  const Clock::time_point start = Clock::now();
  CheckInput(topology, shapes, options);
  material.Validate();
  const int n = static_cast<int>(shapes.size());
  DistanceMatrix result;
  result.pairs = PairsToSolve(n, options.both_directions);
  const int total = static_cast<int>(result.pairs.size());
  const int threads_per_pair = options.interpolation.num_threads;
  result.num_workers = options.num_workers != DistanceMatrixOptions::kAutomatic
                           ? options.num_workers
                           : std::max(1, DefaultNumThreads() / threads_per_pair);
  result.num_workers = std::min(result.num_workers, total);
  InterpolationOptions interpolation = options.interpolation;
  interpolation.progress = internal::CancellationHook(options.cancelled, "distances: cancelled");

  // OpenBLAS held at one thread while the pairs run, however many run next to each
  // other: a pair's bits then depend on threads_per_pair alone.
  internal::SerialBlas serial_blas{internal::SerialBlas::Always()};
  std::mutex mutex;  // guards `done` and the progress callback
  int done = 0;
  std::vector<internal::PathNewtonCache> caches(result.num_workers);  // each worker's Newton structure, pair to pair
  auto cancelled = [&options] { return options.cancelled && options.cancelled(); };
  auto solve = [&](int p, int worker) {
    DistancePair pair = result.pairs[p];
    InterpolationReport report;
    internal::Interpolate(topology, shapes[pair.from], shapes[pair.to], options.num_steps, material, interpolation,
                          &report, &caches[worker]);
    pair.converged = report.converged;
    pair.termination = report.termination;
    pair.message = report.message;
    pair.iterations = report.iterations;
    pair.coarse_iterations = report.coarse_iterations;
    pair.el_residual = report.el_residual;
    pair.energy = report.path_energy;
    pair.distance = std::sqrt(report.path_energy);
    pair.length = report.length;
    pair.seconds = report.seconds;
    ItemOutcome outcome;
    outcome.converged = pair.converged;
    outcome.residual = pair.el_residual;
    outcome.detail = PairDetail(pair);
    std::lock_guard<std::mutex> lock(mutex);
    ++done;
    if (options.progress) {
      DistanceProgress progress;
      progress.done = done;
      progress.total = total;
      progress.elapsed = SecondsSince(start);
      progress.remaining = progress.elapsed * (total - done) / done;
      progress.pair = &pair;
      options.progress(progress);
    }
    return std::make_pair(EncodePair(pair), outcome);
  };
  const internal::ItemRun run =
      internal::RunItems(options.items.get(), total, Fingerprint(shapes, material, options), result.num_workers, solve,
                         cancelled, [&] {
                           std::lock_guard<std::mutex> lock(mutex);
                           return "distances: cancelled after " + std::to_string(done) + " of " +
                                  std::to_string(total) + " pairs";
                         });
  if (!run.gathered) return DistanceMatrix();
  for (int p = 0; p < total; ++p) result.pairs[p] = DecodePair(run.records[p], result.pairs[p]);

  FillMatrices(n, options.both_directions, &result);
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace shellspace
