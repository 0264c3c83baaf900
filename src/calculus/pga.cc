// Principal geodesic analysis at a base point, projection and the model's shapes
// (shellspace/pga.h).
#include "shellspace/pga.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <string>

#include <Eigen/Eigenvalues>

#include "calculus/interpolation_cache.h"
#include "calculus/item_fingerprint.h"
#include "core/bytes.h"
#include "core/item_runner.h"
#include "core/parallel.h"
#include "linalg/serial_threads.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/metric.h"
#include "shellspace/transport.h"
#include "solvers/path_newton.h"

namespace shellspace {
namespace {

using internal::Clock;
using internal::SecondsSince;

Eigen::Map<const Eigen::VectorXd> Flat(const Positions& x) { return {x.data(), 3 * x.rows()}; }

void CheckShape(const Topology& topology, const Positions& shape, const std::string& what) {
  if (shape.rows() != topology.num_vertices)
    throw Error("pga: " + what + " has " + std::to_string(shape.rows()) + " vertices, the mesh " +
                std::to_string(topology.num_vertices));
  if (!shape.allFinite()) throw Error("pga: " + what + " has non-finite coordinates");
}

std::vector<double> NormalizedWeights(const std::vector<double>& weights, int n) {
  if (weights.empty()) return std::vector<double>(n, 1.0 / n);
  if (static_cast<int>(weights.size()) != n)
    throw Error("pga: " + std::to_string(weights.size()) + " weights for " + std::to_string(n) + " shapes");
  double sum = 0.0;
  for (double a : weights) {
    if (!(a >= 0.0) || !std::isfinite(a)) throw Error("pga: weights must be finite and >= 0");
    sum += a;
  }
  if (!(sum > 0.0)) throw Error("pga: the weights are all zero");
  std::vector<double> normalized(weights);
  for (double& a : normalized) a /= sum;
  return normalized;
}

bool AnyFixed(const std::vector<bool>& mask) { return std::find(mask.begin(), mask.end(), true) != mask.end(); }

InterpolationOptions LogOptions(const PgaModel& model, const InterpolationOptions& interpolation) {
  InterpolationOptions options = interpolation;
  options.fixed = {model.fixed, FixedMotion::kLinear};
  return options;
}

ExtrapolationOptions ExpOptions(const PgaModel& model, const ExtrapolationOptions& extrapolation) {
  ExtrapolationOptions options = extrapolation;
  options.fixed = {model.fixed, FixedMotion::kLinear};
  return options;
}

// The aligned logarithm (pga.h) with the geodesic solved by Newton on `cache`'s structure.
Positions AlignedLogarithm(const Topology& topology, const PgaModel& model, const Eigen::VectorXd& areas,
                           const Positions& shape, const InterpolationOptions& options, InterpolationReport* report,
                           Path* path_out, internal::PathNewtonCache* cache) {
  Path path =
      internal::Interpolate(topology, model.mean, shape, model.num_steps, model.material, options, report, cache);
  // Without fixed vertices q_1 is placed only up to a rigid motion (its gauge; W is
  // invariant under a rigid motion of each argument, so the moved path is a geodesic
  // too): take the placement closest to m. (K = 1: q_1 = s, moved likewise.)
  if (!AnyFixed(model.fixed)) path[1] = RigidlyAligned(path[1], model.mean, areas);
  const Positions velocity = static_cast<double>(model.num_steps) * (path[1] - path[0]);
  if (path_out) *path_out = std::move(path);
  return velocity;
}

// A logarithm as an item record (shellspace/item_source.h): its info, then v_i.
std::string EncodeLogarithm(const LogarithmInfo& info, const Positions& log) {
  internal::ByteWriter out;
  out.Put(info.converged).Put(info.termination).PutString(info.message).Put<int32_t>(info.iterations);
  out.Put<int32_t>(info.coarse_iterations).Put(info.path_energy).Put(info.el_residual).Put(info.warm_started);
  out.Put(info.seconds).PutMatrix(log);
  return out.Take();
}

Positions DecodeLogarithm(const std::string& record, int num_vertices, LogarithmInfo* info) {
  internal::ByteReader in(record, "pga");
  info->converged = in.GetBool();
  info->termination = in.Get<Termination>();
  info->message = in.GetString();
  info->iterations = in.Get<int32_t>();
  info->coarse_iterations = in.Get<int32_t>();
  info->path_energy = in.Get<double>();
  info->el_residual = in.Get<double>();
  info->warm_started = in.GetBool();
  info->seconds = in.Get<double>();
  Positions log = in.GetMatrix<Positions>();
  if (!in.at_end() || log.rows() != num_vertices) throw Error("pga: a logarithm's record of another size");
  return log;
}

ItemFingerprint LogFingerprint(const std::vector<Positions>& shapes, const PgaModel& model, const PgaOptions& options,
                               const InterpolationOptions& log_options, int threads_per_log) {
  internal::ByteWriter inputs, settings;
  internal::PutShapes(shapes, &inputs);
  inputs.PutMatrix(model.mean).PutMask(model.fixed).Put<uint64_t>(options.warm_starts.size());
  for (const Path& path : options.warm_starts) internal::PutShapes(path, &inputs);
  settings.Put<int32_t>(model.num_steps);
  internal::PutMaterial(model.material, &settings);
  InterpolationOptions solve = log_options;
  solve.num_threads = threads_per_log;
  internal::PutGeodesicSettings(solve, &settings);
  return {internal::Fnv1a(inputs.bytes()), internal::Fnv1a(settings.bytes())};
}

// The number of concurrent workers for n tasks: `requested` (0: min(num_threads, n)),
// at most n.
int Workers(int num_threads, int requested, int n) {
  return std::max(1, std::min(requested > 0 ? requested : num_threads, n));
}

// Runs task(i, threads_per_task, worker) for i = 0 .. n - 1 on `workers` workers, each
// task's solver on num_threads / workers threads; returns the number of workers.
template <typename Task>
int RunConcurrently(int num_threads, int workers, int n, const Task& task,
                    const std::function<bool()>& cancelled = nullptr) {
  const int per_task = std::max(1, num_threads / workers);
  // The tasks' own solvers run on per_task threads; OpenBLAS's threads would
  // oversubscribe the cores next to `workers` of them.
  internal::SerialBlas serial_blas(workers);
  auto stop = [&cancelled] { return cancelled && cancelled(); };
  if (!internal::ForEachConcurrently(workers, n, [&](int i, int worker) { task(i, per_task, worker); }, stop))
    throw Cancelled("pga: cancelled");
  return workers;
}

}  // namespace

Eigen::VectorXd PgaModel::ExplainedFractions() const {
  const double total = variances.sum();
  if (!(total > 0.0)) return Eigen::VectorXd::Zero(variances.size());
  return variances / total;
}

std::vector<double> DefaultSigmaMultiples() { return {-2.0, -1.0, 1.0, 2.0}; }

PgaModel PrincipalGeodesicAnalysis(const Topology& topology, const std::vector<Positions>& shapes,
                                   const Positions& base, const Material& material, const PgaOptions& options,
                                   PgaReport* report_out) {
  const Clock::time_point start = Clock::now();
  material.Validate();
  const int n = static_cast<int>(shapes.size());
  if (n < 2) throw Error("pga: needs at least 2 shapes, got " + std::to_string(n));
  if (options.num_steps < 1)
    throw Error("pga: the number of steps must be >= 1, got " + std::to_string(options.num_steps));
  if (!(options.rank_tolerance >= 0.0)) throw Error("pga: the rank tolerance must be >= 0");
  if (options.max_modes < 0) throw Error("pga: max_modes must be >= 0");
  CheckShape(topology, base, "the base point");
  for (int i = 0; i < n; ++i) CheckShape(topology, shapes[i], "shape " + std::to_string(i));
  options.fixed.Validate(topology.num_vertices, "pga");
  if (!options.warm_starts.empty() && static_cast<int>(options.warm_starts.size()) != n)
    throw Error("pga: " + std::to_string(options.warm_starts.size()) + " warm starts for " + std::to_string(n) +
                " shapes");
  for (const Path& guess : options.warm_starts) {
    if (guess.empty()) continue;
    if (static_cast<int>(guess.size()) != options.num_steps + 1)
      throw Error("pga: a warm start has " + std::to_string(guess.size()) +
                  " shapes for K + 1 = " + std::to_string(options.num_steps + 1));
    for (const Positions& shape : guess) CheckShape(topology, shape, "a warm start's shape");
  }

  PgaModel model;
  model.faces = topology.faces;
  model.mean = base;
  model.material = material;
  model.num_steps = options.num_steps;
  if (AnyFixed(options.fixed.mask)) model.fixed = options.fixed.mask;
  model.weights = NormalizedWeights(options.weights, n);

  PgaReport report;
  report.logarithms.resize(n);
  report.logs.resize(n);
  const Eigen::VectorXd areas = LumpedVertexAreas(topology, base);
  const InterpolationOptions log_options = LogOptions(model, options.interpolation);
  const int workers = Workers(options.num_threads, options.num_workers, n);
  const int threads_per_log = std::max(1, options.num_threads / workers);
  std::vector<internal::PathNewtonCache> caches(workers);
  std::mutex progress_mutex;
  int done = 0;
  const Clock::time_point logs_start = Clock::now();
  auto solve_log = [&](int i, int worker) {
    const Clock::time_point log_start = Clock::now();
    InterpolationOptions solve = log_options;
    solve.num_threads = threads_per_log;
    solve.progress = internal::CancellationHook(options.cancelled, "pga: cancelled");
    const bool warm = !options.warm_starts.empty() && !options.warm_starts[i].empty();
    if (warm) solve.initial_guess = options.warm_starts[i];
    InterpolationReport log_report;
    const Positions log = AlignedLogarithm(topology, model, areas, shapes[i], solve, &log_report, nullptr, &caches[worker]);
    LogarithmInfo info;
    info.converged = log_report.converged;
    info.termination = log_report.termination;
    info.message = log_report.message;
    info.iterations = log_report.iterations;
    info.coarse_iterations = log_report.coarse_iterations;
    info.path_energy = log_report.path_energy;
    info.el_residual = log_report.el_residual;
    info.warm_started = warm;
    info.seconds = SecondsSince(log_start);
    ItemOutcome outcome;
    outcome.converged = info.converged;
    outcome.residual = info.el_residual;
    char detail[200];
    std::snprintf(detail, sizeof(detail), "shape %d, E_K %.6g, %d iterations, %.2f s%s", i, info.path_energy,
                  info.iterations + info.coarse_iterations, info.seconds, info.converged ? "" : ", NOT CONVERGED");
    outcome.detail = detail;
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      options.progress(++done, n, detail);
    }
    return std::make_pair(EncodeLogarithm(info, log), outcome);
  };
  // The logarithms' solvers run on threads_per_log threads each, OpenBLAS on one
  // however many run next to each other: a logarithm's bits depend on threads_per_log
  // alone.
  internal::ItemRun run;
  {
    internal::SerialBlas serial_blas{internal::SerialBlas::Always()};
    auto stop = [&options] { return options.cancelled && options.cancelled(); };
    run = internal::RunItems(options.items.get(), n, LogFingerprint(shapes, model, options, log_options, threads_per_log),
                             workers, solve_log, stop, [] { return std::string("pga: cancelled"); });
  }
  report.workers = workers;
  if (!run.gathered) {
    if (report_out) *report_out = PgaReport();
    return PgaModel();
  }
  for (int i = 0; i < n; ++i) report.logs[i] = DecodeLogarithm(run.records[i], topology.num_vertices, &report.logarithms[i]);
  report.seconds_logarithms = SecondsSince(logs_start);

  // Gram_ij = v_i^T G v_j with G = 1/2 Hess_2 W[m, .].
  const Eigen::SparseMatrix<double> metric = MetricMatrix(topology, base, material, options.interpolation.hessian);
  Eigen::MatrixXd logs(3 * topology.num_vertices, n);
  for (int i = 0; i < n; ++i) logs.col(i) = Flat(report.logs[i]);
  const Eigen::MatrixXd metric_logs = metric * logs;
  report.gram = logs.transpose() * metric_logs;
  report.gram = 0.5 * (report.gram + report.gram.transpose()).eval();
  for (int i = 0; i < n; ++i) report.logarithms[i].norm = std::sqrt(std::max(0.0, report.gram(i, i)));

  // S = A^{1/2} Gram A^{1/2}; Eigen sorts its eigenvalues increasingly.
  const Eigen::VectorXd sqrt_a = Eigen::Map<const Eigen::VectorXd>(model.weights.data(), n).cwiseSqrt();
  const Eigen::MatrixXd s = sqrt_a.asDiagonal() * report.gram * sqrt_a.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(s);
  if (eigen.info() != Eigen::Success) throw Error("pga: the eigen-decomposition of the Gram matrix failed");
  model.variances = eigen.eigenvalues().reverse().cwiseMax(0.0);
  const Eigen::MatrixXd vectors = eigen.eigenvectors().rowwise().reverse();
  const int cap = options.max_modes > 0 ? std::min(options.max_modes, n) : n;
  for (int j = 0; j < cap; ++j) {
    const double lambda = model.variances(j);
    if (!(lambda > options.rank_tolerance * model.variances(0)) || !(lambda > 0.0)) break;
    const Eigen::VectorXd u = logs * (sqrt_a.asDiagonal() * vectors.col(j)) / std::sqrt(lambda);
    model.modes.push_back(Eigen::Map<const Positions>(u.data(), topology.num_vertices, 3));
  }

  bool converged = true;
  for (int i = 0; i < n && converged; ++i) {
    if (!report.logarithms[i].converged) {
      converged = false;
      report.message = "the logarithm of shape " + std::to_string(i) + ": " + report.logarithms[i].message;
    }
  }
  report.converged = converged;
  if (converged) report.message = std::to_string(n) + " logarithms, " + std::to_string(model.num_modes()) + " modes";
  report.seconds = SecondsSince(start);
  if (report_out) *report_out = std::move(report);
  return model;
}

GeodesicPgaResult GeodesicPga(const Topology& topology, const std::vector<Positions>& shapes, const Material& material,
                              const GeodesicPgaOptions& options) {
  const int n = static_cast<int>(shapes.size());
  if (n < 2) throw Error("pga: needs at least 2 shapes, got " + std::to_string(n));
  GeodesicPgaResult result;
  MeanOptions mean_options = options.mean;
  mean_options.weights = options.pga.weights;
  mean_options.fixed = {options.pga.fixed.mask, FixedMotion::kLinear};
  if (options.pga.cancelled) {
    const std::function<bool()> cancelled = options.pga.cancelled;
    const std::function<void(const std::string&)> progress = options.mean.progress;
    mean_options.progress = [cancelled, progress](const std::string& line) {
      if (cancelled()) throw Cancelled("pga: cancelled");
      if (progress) progress(line);
    };
  }
  result.mean = GeodesicMean(topology, shapes, options.pga.num_steps, material, mean_options, &result.mean_report);
  PgaOptions pga = options.pga;
  pga.max_modes = pga.max_modes > 0 ? std::min(pga.max_modes, n - 1) : n - 1;
  if (options.warm_start_from_mean) {
    pga.warm_starts.clear();
    for (const Path& path : result.mean.paths) pga.warm_starts.emplace_back(path.rbegin(), path.rend());
  }
  result.model = PrincipalGeodesicAnalysis(topology, shapes, result.mean.mean, material, pga, &result.report);
  result.converged = result.mean_report.converged && result.report.converged;
  result.message =
      !result.mean_report.converged ? "the geodesic mean: " + result.mean_report.message : result.report.message;
  return result;
}

Positions ModelLogarithm(const Topology& topology, const PgaModel& model, const Positions& shape,
                         const InterpolationOptions& interpolation, InterpolationReport* report, Path* path) {
  if (!topology.SameConnectivity(model.faces, static_cast<int>(model.mean.rows())))
    throw Error("pga: the shape's connectivity is not the model's");
  CheckShape(topology, shape, "the shape");
  internal::PathNewtonCache cache;
  return AlignedLogarithm(topology, model, LumpedVertexAreas(topology, model.mean), shape,
                          LogOptions(model, interpolation), report, path, &cache);
}

Positions ModelShape(const Topology& topology, const PgaModel& model, const Eigen::VectorXd& coefficients,
                     const ExtrapolationOptions& extrapolation, ShootingReport* report) {
  if (coefficients.size() > model.num_modes())
    throw Error("pga: " + std::to_string(coefficients.size()) + " coefficients for a model of " +
                std::to_string(model.num_modes()) + " modes");
  if (!coefficients.allFinite()) throw Error("pga: non-finite coefficients");
  Positions velocity = Positions::Zero(model.mean.rows(), 3);
  for (int j = 0; j < coefficients.size(); ++j) velocity += coefficients(j) * model.modes[j];
  return Exponential(topology, model.mean, velocity, model.num_steps, model.material, ExpOptions(model, extrapolation),
                     report)
      .back();
}

std::vector<Positions> PrincipalGeodesic(const Topology& topology, const PgaModel& model, int mode,
                                         const std::vector<double>& multiples,
                                         const ExtrapolationOptions& extrapolation, bool* converged) {
  if (mode < 0 || mode >= model.num_modes())
    throw Error("pga: mode " + std::to_string(mode) + " of a model of " + std::to_string(model.num_modes()) + " modes");
  std::vector<Positions> shapes(multiples.size());
  std::vector<char> ok(multiples.size(), 0);
  const double sigma = std::sqrt(model.variances(mode));
  const int count = static_cast<int>(multiples.size());
  auto shoot = [&](int i, int threads, int) {
    Eigen::VectorXd c = Eigen::VectorXd::Zero(mode + 1);
    c(mode) = multiples[i] * sigma;
    ExtrapolationOptions options = extrapolation;
    options.num_threads = threads;
    options.progress = nullptr;
    ShootingReport report;
    shapes[i] = ModelShape(topology, model, c, options, &report);
    ok[i] = report.converged;
  };
  RunConcurrently(extrapolation.num_threads, Workers(extrapolation.num_threads, 0, count), count, shoot);
  if (converged) *converged = std::all_of(ok.begin(), ok.end(), [](char c) { return c != 0; });
  return shapes;
}

double AlignedRmsDistance(const Topology& topology, const Positions& a, const Positions& b, bool align) {
  const Eigen::VectorXd areas = LumpedVertexAreas(topology, a);
  const Positions moved = align ? RigidlyAligned(b, a, areas) : b;
  return std::sqrt(areas.dot((a - moved).rowwise().squaredNorm()) / areas.sum());
}

Projection Project(const Topology& topology, const PgaModel& model, const Positions& shape, int num_modes,
                   const InterpolationOptions& interpolation, const ExtrapolationOptions& extrapolation) {
  if (num_modes < 1 || num_modes > model.num_modes())
    throw Error("pga: the projection needs 1 <= J <= " + std::to_string(model.num_modes()) +
                " (the model's modes), got J = " + std::to_string(num_modes));
  Projection result;
  const Positions v = ModelLogarithm(topology, model, shape, interpolation, &result.logarithm);
  const Eigen::SparseMatrix<double> metric = MetricMatrix(topology, model.mean, model.material, interpolation.hessian);
  const Eigen::VectorXd metric_v = metric * Flat(v);
  result.coefficients.resize(num_modes);
  for (int j = 0; j < num_modes; ++j) result.coefficients(j) = Flat(model.modes[j]).dot(metric_v);
  const double norm2 = std::max(0.0, Flat(v).dot(metric_v));
  result.log_norm = std::sqrt(norm2);
  result.residual_norm = std::sqrt(std::max(0.0, norm2 - result.coefficients.squaredNorm()));
  result.reconstruction = ModelShape(topology, model, result.coefficients, extrapolation, &result.exponential);
  result.error = ElasticEnergy(topology, shape, result.reconstruction, model.material).total;
  result.aligned_rms = AlignedRmsDistance(topology, shape, result.reconstruction, !AnyFixed(model.fixed));
  result.converged = result.logarithm.converged && result.exponential.converged;
  result.message = !result.logarithm.converged     ? "logarithm: " + result.logarithm.message
                   : !result.exponential.converged ? "exponential: " + result.exponential.message
                                                   : "converged";
  return result;
}

}  // namespace shellspace
