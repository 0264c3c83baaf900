#include "shellspace/mean.h"

#include <cmath>
#include <cstdio>
#include <algorithm>
#include <functional>
#include <limits>
#include <string>

#include "shellspace/elastic_energy.h"
#include "shellspace/gauge.h"
#include "shellspace/transport.h"
#include "calculus/geodesic_options.h"
#include "calculus/interpolation_cache.h"
#include "core/parallel.h"
#include "linalg/fill_ordering.h"
#include "linalg/serial_threads.h"
#include "model/shape_graph.h"
#include "solvers/path_newton.h"

namespace shellspace {
namespace {

using internal::Clock;
using internal::SecondsSince;

void CheckCollection(const Topology& topology, const std::vector<Positions>& shapes, const MeanOptions& options,
                     const char* where) {
  const std::string w = where;
  if (shapes.empty()) throw Error(w + ": no shapes");
  for (std::size_t i = 0; i < shapes.size(); ++i) {
    if (shapes[i].rows() != topology.num_vertices)
      throw Error(w + ": shape " + std::to_string(i) + " has " + std::to_string(shapes[i].rows()) +
                  " vertices, the topology " + std::to_string(topology.num_vertices));
    if (!shapes[i].allFinite()) throw Error(w + ": shape " + std::to_string(i) + " has non-finite coordinates");
  }
  if (!options.weights.empty()) {
    if (options.weights.size() != shapes.size())
      throw Error(w + ": " + std::to_string(options.weights.size()) + " weights for " +
                  std::to_string(shapes.size()) + " shapes");
    double sum = 0.0;
    for (double a : options.weights) {
      if (!(a >= 0.0) || !std::isfinite(a)) throw Error(w + ": weights must be finite and >= 0");
      sum += a;
    }
    if (!(sum > 0.0)) throw Error(w + ": the weights are all zero");
  }
  if (options.initial_mean.size() > 0 &&
      (options.initial_mean.rows() != topology.num_vertices || !options.initial_mean.allFinite()))
    throw Error(w + ": the initial mean needs " + std::to_string(topology.num_vertices) + " finite vertices");
  options.fixed.ValidateLinear(topology.num_vertices, w);
  if (!(options.relative_tolerance >= 0) || !(options.absolute_tolerance >= 0))
    throw Error(w + ": tolerances must be >= 0");
  if (options.max_iterations < 0) throw Error(w + ": max_iterations must be >= 0");
}

std::vector<double> NormalizedWeights(const std::vector<double>& weights, std::size_t n) {
  std::vector<double> a = weights.empty() ? std::vector<double>(n, 1.0) : weights;
  double sum = 0.0;
  for (double x : a) sum += x;
  for (double& x : a) x /= sum;
  return a;
}

// The fixed vertices of `shape` moved to sum_i a_i s_i.
void PlaceFixedAtAverage(const std::vector<Positions>& shapes, const std::vector<double>& weights,
                         const std::vector<bool>& mask, Positions* shape) {
  for (int v = 0; v < static_cast<int>(mask.size()); ++v) {
    if (!mask[v]) continue;
    Eigen::RowVector3d average = Eigen::RowVector3d::Zero();
    for (std::size_t i = 0; i < shapes.size(); ++i) average += weights[i] * shapes[i].row(v);
    shape->row(v) = average;
  }
}

double Objective(const Topology& topology, const std::vector<Positions>& shapes, const std::vector<double>& weights,
                 const Positions& mean, const Material& material) {
  double objective = 0.0;
  for (std::size_t i = 0; i < shapes.size(); ++i)
    if (weights[i] > 0.0) objective += weights[i] * ElasticEnergy(topology, shapes[i], mean, material).total;
  return objective;
}

// The elastic average's default start (MeanOptions::initial_mean): the input that the
// others deform into most cheaply, which is free of degenerate triangles and is the
// minimizer for one shape or a single non-zero weight, or the inputs' average, often
// nearer the minimizer, where its objective is lower. `start_index`: the input, or -1.
Positions StartingMean(const Topology& topology, const std::vector<Positions>& shapes,
                       const std::vector<double>& weights, const Material& material, const FixedVertices& fixed,
                       int* start_index) {
  double best = std::numeric_limits<double>::infinity();
  for (int j = 0; j < static_cast<int>(shapes.size()); ++j) {
    const double objective = Objective(topology, shapes, weights, shapes[j], material);
    if (objective < best) best = objective, *start_index = j;
  }
  if (*start_index < 0) throw Error("elastic average: every input degenerates in another (infinite energies)");
  const Positions& input = shapes[*start_index];
  if (std::count_if(weights.begin(), weights.end(), [](double a) { return a > 0.0; }) < 2) return input;
  Positions average = Positions::Zero(topology.num_vertices, 3);
  for (std::size_t i = 0; i < shapes.size(); ++i)
    average += weights[i] * (fixed.Any() ? shapes[i] : RigidlyAligned(shapes[i], input));
  PlaceFixedAtAverage(shapes, weights, fixed.mask, &average);
  if (!(Objective(topology, shapes, weights, average, material) < best)) return input;
  *start_index = -1;
  return average;
}

// The initial paths of the geodesic mean only seed the joint solve, which corrects them
// anyway as the mean moves: a looser solve would cost joint iterations, a tighter one
// more than the joint iteration it might save.
constexpr double kInitialPathRelativeTolerance = 1e-3;

struct NewtonResult {
  internal::NewtonReport newton;
  double tolerance = 0.0;
};

// Minimizes the graph's energy over its free shapes in `all` (one DOF basis per free
// shape, from its starting position), to the relative tolerance of its gradient at
// `scale` (all the graph's shapes; null: the start).
// `segment_group`: the group of each of the graph's segments (one per input or path):
// the sums over them run group by group, the same whatever MeanOptions::processes.
NewtonResult SolveGraph(const Topology& topology, const Material& material, const MeanOptions& options,
                        internal::ShapeGraph graph, const std::vector<int>& segment_group,
                        NewtonLinearSolver linear_solver, std::vector<Positions>* all,
                        const std::vector<Positions>* scale = nullptr) {
  std::vector<VertexDofs> dofs;
  for (int b = 0; b < graph.num_blocks(); ++b)
    dofs.push_back(ChooseVertexDofs(topology, (*all)[graph.shape(b)], options.fixed.mask));
  internal::PathNewtonProblem problem(topology, material, std::move(graph), std::move(dofs), options.fixed.mask,
                                      options.hessian, options.num_threads, options.reduce_model);
  problem.SetSegmentGroups(segment_group, options.processes);
  problem.SetDroppedEnergy(*all);
  Eigen::VectorXd gradient;
  double el = 0.0;
  problem.Evaluate(scale ? *scale : *all, &gradient, &el, nullptr);
  NewtonResult result;
  result.tolerance = std::max(options.relative_tolerance * (std::isfinite(el) ? el : 0.0), options.absolute_tolerance);
  internal::NewtonOptions newton;
  newton.tolerance = result.tolerance;
  newton.continue_to_rounding_floor = options.continue_to_rounding_floor;
  newton.linear_solver = linear_solver;
  newton.ordering = internal::CholeskyOrderingOf(options.ordering);
  newton.max_iterations = options.max_iterations;
  newton.num_threads = options.num_threads;
  newton.progress = options.progress;
  result.newton = internal::MinimizePathEnergyNewton(problem, all, newton);
  return result;
}

void FillReport(const NewtonResult& r, MeanReport* report) {
  report->converged = r.newton.converged;
  report->termination = r.newton.termination;
  report->message = r.newton.message;
  report->iterations = r.newton.iterations;
  report->initial_el_residual = r.newton.initial_el_residual;
  report->el_residual = r.newton.el_residual;
  report->tolerance = r.newton.tolerance;
}

}  // namespace

Positions ElasticAverage(const Topology& topology, const std::vector<Positions>& shapes, const Material& material,
                         const MeanOptions& options, MeanReport* report) {
  const Clock::time_point start = Clock::now();
  // The same bits in every process of a run and in a process alone (MeanOptions::processes):
  // OpenBLAS sizes its pool by the cores the process may use (mpirun binds each rank to
  // a core), and its dense kernels' rounding follows.
  internal::SerialBlas serial_blas{internal::SerialBlas::Always{}};
  material.Validate();
  CheckCollection(topology, shapes, options, "elastic average");
  const int n = static_cast<int>(shapes.size());
  const std::vector<double> weights = NormalizedWeights(options.weights, shapes.size());
  int start_index = -1;
  Positions mean = options.initial_mean;
  if (mean.size() == 0) mean = StartingMean(topology, shapes, weights, material, options.fixed, &start_index);
  PlaceFixedAtAverage(shapes, weights, options.fixed.mask, &mean);
  // The shapes of the graph: the inputs (constant) and the mean (free, last).
  std::vector<Positions> all = shapes;
  all.push_back(mean);
  std::vector<internal::ShapeSegment> segments;
  std::vector<int> segment_group;
  for (int i = 0; i < n; ++i)
    if (weights[i] > 0.0) segment_group.push_back(static_cast<int>(segments.size())), segments.push_back({i, n, weights[i]});
  const NewtonResult r = SolveGraph(topology, material, options, internal::ShapeGraph(n + 1, {n}, segments),
                                    segment_group, options.linear_solver, &all);
  mean = std::move(all.back());
  if (report) {
    *report = MeanReport();
    FillReport(r, report);
    report->start_index = start_index;
    report->weights = weights;
    for (int i = 0; i < n; ++i) report->energies.push_back(ElasticEnergy(topology, shapes[i], mean, material).total);
    for (int i = 0; i < n; ++i) report->objective += weights[i] * report->energies[i];
    report->seconds = SecondsSince(start);
  }
  return mean;
}

namespace {

// The geodesic mean's coarse levels and inserted midpoints only seed the K-step joint
// solve, which converges quadratically from them (as interpolation's coarse to fine).
constexpr double kCoarseRelativeTolerance = 1e-6;

InterpolationOptions PathOptions(const MeanOptions& options, double relative_tolerance) {
  InterpolationOptions geodesic = internal::GeodesicOptionsOf(options);
  geodesic.relative_tolerance = std::max(options.relative_tolerance, relative_tolerance);
  geodesic.absolute_tolerance = options.absolute_tolerance;
  geodesic.max_iterations = options.max_iterations;
  return geodesic;
}

// Minimizes sum_i a_i E_K over the mean and the inner shapes of `paths` (paths[i]:
// s_i .. mean, K + 1 >= 3 shapes, all ending at the same mean; empty where a_i = 0),
// in place. The tolerance is relative to the gradient with linear paths from the inputs
// to the starting mean (as interpolation's to the linear blend's): a scale of the
// problem that does not depend on how good the initial paths are.
NewtonResult SolveJointPaths(const Topology& topology, const std::vector<Positions>& shapes,
                             const std::vector<double>& weights, const Material& material, const MeanOptions& options,
                             std::vector<Path>* paths) {
  const int n = static_cast<int>(shapes.size());
  int K = 0;
  for (const Path& path : *paths) K = std::max(K, static_cast<int>(path.size()) - 1);
  // The graph's shapes: the inputs (constant), then the K - 1 inner shapes of each path
  // with a non-zero weight, then the mean; the free ones in that order, so that each
  // path's blocks are contiguous and the mean's block comes last.
  std::vector<Positions> all = shapes, linear = shapes;
  std::vector<int> free_shapes, first_inner(n, -1);
  std::vector<internal::ShapeSegment> segments;
  std::vector<int> segment_group;  // a group per path
  const int mean_index =
      n + (K - 1) * static_cast<int>(std::count_if(weights.begin(), weights.end(), [](double a) { return a > 0.0; }));
  Positions mean;
  for (int i = 0; i < n; ++i) {
    if (weights[i] <= 0.0) continue;
    Path& path = (*paths)[i];
    mean = path.back();
    first_inner[i] = static_cast<int>(all.size());
    int previous = i;
    for (int k = 1; k < K; ++k) {
      const int index = static_cast<int>(all.size());
      linear.push_back(Blend(shapes[i], path.back(), double(k) / K));
      for (int v = 0; v < static_cast<int>(options.fixed.mask.size()); ++v)
        if (options.fixed.mask[v]) linear.back().row(v) = path[k].row(v);
      all.push_back(std::move(path[k]));
      free_shapes.push_back(index);
      segments.push_back({previous, index, weights[i] * K});
      previous = index;
    }
    segments.push_back({previous, mean_index, weights[i] * K});
    segment_group.resize(segments.size(), segment_group.empty() ? 0 : segment_group.back() + 1);
  }
  all.push_back(mean);
  linear.push_back(mean);
  free_shapes.push_back(mean_index);
  // Every path couples to the mean: one joint factorization would fill the mean's rows
  // and columns across all paths; the per-shape block factors do not.
  const NewtonResult r = SolveGraph(topology, material, options,
                                    internal::ShapeGraph(static_cast<int>(all.size()), free_shapes, segments),
                                    segment_group, NewtonLinearSolver::kBlockPcg, &all, &linear);
  for (int i = 0; i < n; ++i) {
    if (first_inner[i] < 0) continue;
    Path& path = (*paths)[i];
    for (int k = 1; k < K; ++k) path[k] = std::move(all[first_inner[i] + k - 1]);
    path.back() = all.back();
  }
  return r;
}

// paths[i] = solve(i, &its Newton iterations) for every i with a_i > 0, path i solved
// by process i mod size (MeanOptions::processes) and then sent to every process; the
// iterations are added to *iterations. Each solve depends only on its path's inputs.
void SolveEachPath(const std::vector<double>& weights, const ProcessGroup& processes,
                   const std::function<Path(int, int*)>& solve, std::vector<Path>* paths, int* iterations) {
  const int n = static_cast<int>(weights.size());
  const bool distributed = processes.distributed();
  auto mine = [&](int i) { return !distributed || i % processes.size == processes.rank; };
  std::vector<double> buffer;  // per own path: iterations, shapes, vertices, then the coordinates
  for (int i = 0; i < n; ++i) {
    if (weights[i] <= 0.0 || !mine(i)) continue;
    int its = 0;
    (*paths)[i] = solve(i, &its);
    *iterations += its;
    if (!distributed) continue;
    const Path& path = (*paths)[i];
    buffer.push_back(its);
    buffer.push_back(static_cast<double>(path.size()));
    buffer.push_back(static_cast<double>(path.front().rows()));
    for (const Positions& shape : path) buffer.insert(buffer.end(), shape.data(), shape.data() + shape.size());
  }
  if (!distributed) return;
  const std::vector<std::vector<double>> all = processes.AllGather(buffer);
  std::vector<std::size_t> at(processes.size, 0);
  for (int i = 0; i < n; ++i) {
    if (weights[i] <= 0.0) continue;
    const int r = i % processes.size;
    const double* p = all[r].data() + at[r];
    const int shapes = static_cast<int>(p[1]), rows = static_cast<int>(p[2]);
    at[r] += 3 + static_cast<std::size_t>(shapes) * rows * 3;
    if (r == processes.rank) continue;
    *iterations += static_cast<int>(p[0]);
    Path& path = (*paths)[i];
    path.assign(shapes, Positions(rows, 3));
    for (int k = 0; k < shapes; ++k) std::copy_n(p + 3 + static_cast<std::size_t>(k) * rows * 3, rows * 3, path[k].data());
  }
}

// The K-step geodesic mean's paths from `mean` (paths empty where a_i = 0), and the
// Newton iterations spent on them. For even K >= 4 (coarse to fine): the K/2-step
// geodesic mean, each path refined by the geodesic midpoints of its neighbouring shapes.
// Otherwise loosely solved geodesics s_i -> mean: Interpolate brings its continuation
// and coarse to fine where the linear blend is far from the path (a rolled plate's
// blend compresses its membrane); the joint solve then corrects the paths and moves the
// mean.
std::vector<Path> InitialPaths(const Topology& topology, const std::vector<Positions>& shapes,
                               const std::vector<double>& weights, int K, const Material& material,
                               const MeanOptions& options, const Positions& mean, int* iterations) {
  const int n = static_cast<int>(shapes.size());
  std::vector<Path> paths(n);
  if (options.coarse_to_fine && K >= 4 && K % 2 == 0) {
    std::vector<Path> coarse = InitialPaths(topology, shapes, weights, K / 2, material, options, mean, iterations);
    MeanOptions coarse_options = options;
    coarse_options.relative_tolerance = std::max(options.relative_tolerance, kCoarseRelativeTolerance);
    coarse_options.continue_to_rounding_floor = false;
    if (options.progress) options.progress("geodesic mean: solving with K = " + std::to_string(K / 2));
    const NewtonResult r = SolveJointPaths(topology, shapes, weights, material, coarse_options, &coarse);
    *iterations += r.newton.iterations;
    InterpolationOptions midpoint = PathOptions(options, kInitialPathRelativeTolerance);
    midpoint.coarse_to_fine = false;
    SolveEachPath(weights, options.processes, [&](int i, int* its) {
      internal::PathNewtonCache cache;  // the path's midpoint solves (one per process' path, as above)
      Path path;
      for (int j = 0; j < K / 2; ++j) {
        InterpolationReport report;
        const Path triple =
            internal::Interpolate(topology, coarse[i][j], coarse[i][j + 1], 2, material, midpoint, &report, &cache);
        *its += report.iterations + report.coarse_iterations;
        path.push_back(coarse[i][j]);
        path.push_back(triple[1]);
      }
      path.push_back(coarse[i].back());
      return path;
    }, &paths, iterations);
    if (options.progress) options.progress("geodesic mean: midpoints inserted, solving with K = " + std::to_string(K));
    return paths;
  }
  const InterpolationOptions geodesic = PathOptions(options, kInitialPathRelativeTolerance);
  SolveEachPath(weights, options.processes, [&](int i, int* its) {
    // A cache per path: a solve's last bits may depend on the solves its cache served
    // before, and which paths a process solves depends on the number of processes.
    internal::PathNewtonCache cache;
    if (options.progress)
      options.progress("geodesic mean: initial path " + std::to_string(i + 1) + " of " + std::to_string(n) +
                       " (K = " + std::to_string(K) + ")");
    InterpolationReport report;
    Path path = internal::Interpolate(topology, shapes[i], mean, K, material, geodesic, &report, &cache);
    *its = report.iterations + report.coarse_iterations;
    return path;
  }, &paths, iterations);
  return paths;
}

}  // namespace

GeodesicMeanResult GeodesicMean(const Topology& topology, const std::vector<Positions>& shapes, int num_steps,
                                const Material& material, const MeanOptions& options, MeanReport* report) {
  const Clock::time_point start = Clock::now();
  internal::SerialBlas serial_blas{internal::SerialBlas::Always{}};  // (as ElasticAverage's)
  material.Validate();
  CheckCollection(topology, shapes, options, "geodesic mean");
  if (num_steps < 1) throw Error("geodesic mean: the number of steps K must be >= 1, got " + std::to_string(num_steps));
  const int n = static_cast<int>(shapes.size());
  const int K = num_steps;
  const std::vector<double> weights = NormalizedWeights(options.weights, shapes.size());
  GeodesicMeanResult result;
  MeanReport final_report;
  int elastic_average_iterations = 0, coarse_iterations = 0;
  Positions mean = options.initial_mean;
  if (mean.size() == 0 || K == 1) {
    if (options.progress && K > 1) options.progress("geodesic mean: starting from the elastic average");
    MeanOptions start_options = options;  // a start only, unless it is the result (K = 1)
    if (K > 1) start_options.continue_to_rounding_floor = false;
    mean = ElasticAverage(topology, shapes, material, start_options, &final_report);
    if (K > 1) elastic_average_iterations = final_report.iterations;
  }
  result.paths.resize(n);
  if (K == 1) {
    result.mean = mean;
    for (int i = 0; i < n; ++i)
      if (weights[i] > 0.0) result.paths[i] = {shapes[i], mean};
  } else {
    PlaceFixedAtAverage(shapes, weights, options.fixed.mask, &mean);
    result.paths = InitialPaths(topology, shapes, weights, K, material, options, mean, &coarse_iterations);
    const NewtonResult r = SolveJointPaths(topology, shapes, weights, material, options, &result.paths);
    FillReport(r, &final_report);
    for (const Path& path : result.paths)
      if (!path.empty()) result.mean = path.back();
  }
  if (report) {
    // The final solve's convergence (the elastic average's for K = 1); the rest is the mean's.
    *report = final_report;
    report->start_index = -1;
    report->energies.clear();
    report->objective = 0.0;
    report->elastic_average_iterations = elastic_average_iterations;
    report->coarse_iterations = coarse_iterations;
    report->weights = weights;
    for (int i = 0; i < n; ++i) {
      const double energy =
          result.paths[i].empty() ? 0.0 : EvaluatePathEnergy(topology, result.paths[i], material, options.num_threads).energy;
      report->energies.push_back(energy);
      report->objective += weights[i] * energy;
    }
    report->seconds = SecondsSince(start);
  }
  return result;
}

}  // namespace shellspace
