#include "shellspace/interpolation.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include <Eigen/Geometry>
#include <ceres/ceres.h>

#include "shellspace/mean.h"
#include "shellspace/mesh_hierarchy.h"
#include "shellspace/rigid_blend.h"
#include "calculus/geodesic_options.h"
#include "calculus/interpolation_cache.h"
#include "core/parallel.h"
#include "core/triangle_geometry.h"
#include "linalg/fill_ordering.h"
#include "linalg/serial_threads.h"
#include "multires/multires_interpolation.h"
#include "solvers/ceres_termination.h"
#include "solvers/path_newton.h"

namespace shellspace {
namespace {

using internal::Clock;
using internal::SecondsSince;

// Coarse to fine: the K/2-step geodesic and the inserted midpoints only seed the
// K-step solve, which converges quadratically from them; solving them more tightly
// costs more than the one extra K-step iteration it might save.
constexpr double kCoarseRelativeTolerance = 1e-6;
constexpr double kMidpointRelativeTolerance = 1e-3;

void CheckInput(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                const InterpolationOptions& options) {
  if (num_steps < 1) throw Error("interpolation: the number of steps K must be >= 1, got " + std::to_string(num_steps));
  if (a.rows() != topology.num_vertices || b.rows() != topology.num_vertices)
    throw Error("interpolation: end shapes have " + std::to_string(a.rows()) + " and " + std::to_string(b.rows()) +
                " vertices, the topology " + std::to_string(topology.num_vertices));
  if (!a.allFinite() || !b.allFinite()) throw Error("interpolation: an end shape has non-finite coordinates");
  options.fixed.ValidateLinear(topology.num_vertices, "interpolation");
  if (!(options.relative_tolerance >= 0) || !(options.absolute_tolerance >= 0))
    throw Error("interpolation: tolerances must be >= 0");
  if (options.max_iterations < 0) throw Error("interpolation: max_iterations must be >= 0");
  if (!(options.time_limit_seconds >= 0) || !std::isfinite(options.time_limit_seconds))
    throw Error("interpolation: the time limit must be a finite number of seconds >= 0 (0: none)");
  if (options.levels < 1 && options.levels != InterpolationOptions::kAutomaticLevels)
    throw Error("interpolation: levels must be >= 1 or automatic, got " + std::to_string(options.levels));
}

using internal::TriangleArea;

// Why a solve that did not converge may be out of Newton's reach, said in its message:
// a triangle whose area changes between A and B by more than this factor (a sliver
// that the path must open or close). The membrane's log-det barrier makes the geodesic
// change such an area geometrically (by the same factor per step), far from the linear
// blend Newton starts from, and the sliver's element gradients grow like 1 / its
// width, so the EL residual stays large while E is already near its minimum. In
// tests/test_extremes.cc (NearDegenerateTrianglesNeverCollapse: plate, K = 4, sliver
// in A only) an area ratio of 1e3 converges in 6 iterations, 1e4 not in 200.
constexpr double kSliverAreaRatio = 1e3;

// "; triangle T changes its area R-fold ..." or "" (no triangle beyond kSliverAreaRatio).
std::string SliverNote(const Topology& topology, const Positions& a, const Positions& b) {
  double worst = kSliverAreaRatio, area_a = 0.0, area_b = 0.0;
  int worst_face = -1;
  for (int f = 0; f < topology.num_faces(); ++f) {
    const double area[2] = {TriangleArea(topology, a, f), TriangleArea(topology, b, f)};
    const double ratio = std::max(area[0], area[1]) / std::min(area[0], area[1]);
    if (ratio > worst) worst = ratio, worst_face = f, area_a = area[0], area_b = area[1];
  }
  if (worst_face < 0) return "";
  char note[300];
  std::snprintf(note, sizeof(note),
                "; triangle %d changes its area %.3g-fold between A and B (%.3g -> %.3g): a near-degenerate "
                "triangle the path must open or close geometrically, beyond what Newton reaches from the linear "
                "blend (remesh it, or allow more iterations)",
                worst_face, worst, area_a, area_b);
  return note;
}

// rho = eta / (mean edge length of A)^2, the dimensionless bending stiffness: above
// kBendingDominated bending dominates, below kMembraneDominated the membrane does.
constexpr double kBendingDominated = 10.0;
constexpr double kMembraneDominated = 1e-3;

double StiffnessRatio(const Topology& topology, const Positions& a, const Material& material) {
  if (topology.edges.empty()) return 0.0;
  double length = 0.0;
  for (const auto& [u, v] : topology.edges) length += (a.row(u) - a.row(v)).norm();
  length /= topology.edges.size();
  return material.bending_weight / (length * length);
}

// An inner shape whose triangle has less than this fraction of the smaller of its areas
// in A and B is compressed (RegimeNote).
constexpr double kCompressedArea = 0.5;

// Why a solve that did not converge failed, by its regime, for its message ("" if
// nothing is known). Bending-dominated: a hinge costs (theta - theta~)^2 |e|^2 / A with
// |e| and A of the undeformed shape of its step, so a path that first narrows the shell
// along its hinges (short hinge edges, cheap bending) and bends it afterwards pays less
// than an isometric bending, against a membrane cost that the log-det barrier makes grow
// only logarithmically in the compression. The geodesic then narrows the shell the more
// the larger eta is (the plate rolled by 3 pi / 2, K = 8: to a fifth of its width halfway
// at eta = 1), towards degenerate triangles, and Newton's Hessian is indefinite on the
// way. Membrane-dominated: a compressed membrane that the bending hardly resists wrinkles.
std::string RegimeNote(const Topology& topology, const Positions& a, const Positions& b, const Path& path,
                       const Material& material, int indefinite_iterations, int iterations) {
  const double rho = StiffnessRatio(topology, a, material);
  char note[700];
  if (rho > kBendingDominated) {
    double worst = kCompressedArea;
    int worst_face = -1, worst_shape = -1;
    for (int k = 1; k + 1 < static_cast<int>(path.size()); ++k) {
      for (int f = 0; f < topology.num_faces(); ++f) {
        const double ratio = TriangleArea(topology, path[k], f) /
                             std::min(TriangleArea(topology, a, f), TriangleArea(topology, b, f));
        if (ratio < worst) worst = ratio, worst_face = f, worst_shape = k;
      }
    }
    if (worst_face < 0) return "";
    std::snprintf(note, sizeof(note),
                  "; bending dominates (eta / edge length^2 = %.3g) and the path compresses the shell (triangle %d "
                  "of shape %d has %.2g of its smaller area in A and B): W weights a hinge by |e|^2 / A of its "
                  "undeformed shape, so narrowing the shell first makes bending it cheaper, and the geodesic "
                  "approaches degenerate triangles the more the larger eta is; a smaller bending weight or more "
                  "iterations may converge, a larger one makes it harder",
                  rho, worst_face, worst_shape, worst);
    return note;
  }
  if (rho < 1.0 && indefinite_iterations >= std::max(1, iterations / 4)) {
    std::snprintf(note, sizeof(note),
                  "; a compressed membrane with little bending stiffness (eta / edge length^2 = %.3g) wrinkles: a "
                  "larger bending weight, more iterations or more continuation levels may converge",
                  rho);
    return note;
  }
  return "";
}

// Fixed vertices of inner shape k sit at their linear blend of the end shapes.
void PlaceFixedVertices(const std::vector<bool>& fixed, Path* path) {
  const int num_steps = static_cast<int>(path->size()) - 1;
  for (int k = 1; k < num_steps; ++k)
    for (int v = 0; v < static_cast<int>(fixed.size()); ++v)
      if (fixed[v]) (*path)[k].row(v) = Blend(path->front().row(v), path->back().row(v), double(k) / num_steps);
}

struct SolveResult {
  bool converged = false;
  Termination termination = Termination::kConverged;
  std::string message;
  int iterations = 0;
  double initial_el = 0.0, el = 0.0;
  double tolerance = 0.0;
  double seconds_derivatives = 0.0, seconds_linear_solves = 0.0, seconds_line_search = 0.0;
  ModelSize modelled, full;
  int indefinite_iterations = 0;  // Newton's (path_newton.h)
};

// Minimizes E over the inner shapes of `path` (initial guess, end shapes and fixed
// vertices in place) with the chosen solver.
SolveResult SolvePathNewton(const Topology& topology, const Material& material, const InterpolationOptions& options,
                            double tolerance, Path* path, internal::PathNewtonCache* cache) {
  const int num_steps = static_cast<int>(path->size()) - 1;
  std::vector<VertexDofs> dofs;
  for (int k = 1; k < num_steps; ++k) dofs.push_back(ChooseVertexDofs(topology, (*path)[k], options.fixed.mask));
  internal::PathNewtonCache local;  // for this solve only, without a cache
  if (!cache) cache = &local;
  internal::PathNewtonProblem& problem =
      cache->Problem(topology, material, internal::ShapeGraph::Chain(num_steps), std::move(dofs), options.fixed.mask,
                     options.hessian, options.num_threads, options.reduce_model);
  problem.SetDroppedEnergy(*path);
  internal::NewtonOptions newton;
  newton.tolerance = tolerance;
  newton.continue_to_rounding_floor = options.continue_to_rounding_floor;
  // The best iterate by the residual the report gives.
  newton.continued_residual = [&](const Path& p) {
    return PathEulerLagrangeResidual(topology, p, material, options.fixed.mask, options.num_threads);
  };
  newton.linear_solver = options.linear_solver;
  newton.ordering = internal::CholeskyOrderingOf(options.ordering);
  newton.max_iterations = options.max_iterations;
  newton.time_limit_seconds = options.time_limit_seconds;
  newton.num_threads = options.num_threads;
  newton.progress = options.progress;
  const internal::NewtonReport r =
      internal::MinimizePathEnergyNewton(problem, path, newton, cache->solver_state());
  return {r.converged,          r.termination,       r.message,           r.iterations,
          r.initial_el_residual, r.el_residual,       r.tolerance,
          r.seconds_derivatives, r.seconds_factorization, r.seconds_line_search,
          problem.modelled(),    problem.full(),      r.indefinite_iterations};
}

// Stops Ceres when the Euler-Lagrange residual (hand-derived gradient) is small enough.
class ElStoppingCallback : public ceres::IterationCallback {
 public:
  ElStoppingCallback(const Topology& topology, const Material& material, const InterpolationOptions& options,
                     double tolerance, const Path* path)
      : topology_(topology),
        material_(material),
        options_(options),
        path_(path),
        start_(Clock::now()),
        tolerance_(tolerance) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration > 0 && !summary.step_is_successful) return ceres::SOLVER_CONTINUE;
    el_ = PathEulerLagrangeResidual(topology_, *path_, material_, options_.fixed.mask);
    if (summary.iteration == 0) initial_el_ = el_;
    iterations_ = summary.iteration;
    if (options_.progress && summary.iteration > 0) {
      char buffer[200];
      std::snprintf(buffer, sizeof(buffer), "ceres  %3d  E %.12g  EL %.3e  radius %.2g  (%.2f s)", summary.iteration,
                    summary.cost, el_, summary.trust_region_radius,
                    SecondsSince(start_));
      options_.progress(buffer);
    }
    return el_ <= tolerance_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

  double el() const { return el_; }
  double initial_el() const { return initial_el_; }
  double tolerance() const { return tolerance_; }
  int iterations() const { return iterations_; }

 private:
  const Topology& topology_;
  const Material& material_;
  const InterpolationOptions& options_;
  const Path* path_;
  Clock::time_point start_;
  double tolerance_;
  double el_ = 0.0, initial_el_ = 0.0;
  int iterations_ = 0;
};

SolveResult SolvePathCeres(const Topology& topology, const Material& material, const InterpolationOptions& options,
                           double tolerance, Path* path) {
  ceres::Problem problem;
  PathEnergyOptions energy_options;
  energy_options.fixed = options.fixed.mask;
  energy_options.reduce_model = options.reduce_model;
  const PathEnergyBlocks blocks = AddPathEnergy(&problem, topology, path, material, energy_options);
  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type =
      options.ceres_strategy == CeresStrategy::kDogleg ? ceres::DOGLEG : ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type =
      options.ceres_linear_solver == CeresLinearSolver::kCgnr ? ceres::CGNR : ceres::SPARSE_NORMAL_CHOLESKY;
  solver.sparse_linear_algebra_library_type =
      options.ceres_linear_solver == CeresLinearSolver::kEigenSparseCholesky ? ceres::EIGEN_SPARSE : ceres::SUITE_SPARSE;
  if (!ceres::IsSparseLinearAlgebraLibraryTypeAvailable(solver.sparse_linear_algebra_library_type))
    throw Error("interpolation: this Ceres build lacks the sparse linear algebra library asked for");
  // Ceres' default initial radius (1e4) costs about twice the iterations here.
  solver.initial_trust_region_radius = 1e10;
  solver.max_num_iterations = options.max_iterations;
  if (options.time_limit_seconds > 0.0) solver.max_solver_time_in_seconds = options.time_limit_seconds;
  solver.num_threads = options.num_threads;
  // The Euler-Lagrange criterion decides; Ceres' own tests only stop true stagnation.
  solver.function_tolerance = 1e-16;
  solver.gradient_tolerance = 0.0;
  solver.parameter_tolerance = 1e-16;
  solver.logging_type = ceres::SILENT;
  solver.update_state_every_iteration = true;
  ElStoppingCallback callback(topology, material, options, tolerance, path);
  solver.callbacks.push_back(&callback);
  ceres::Solver::Summary summary;
  internal::SolveCeres(solver, &problem, &summary);
  SolveResult result;
  result.el = PathEulerLagrangeResidual(topology, *path, material, options.fixed.mask);
  result.initial_el = callback.initial_el();
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.converged = result.el <= tolerance;
  result.termination = result.converged ? Termination::kConverged : internal::CeresTermination(summary);
  if (result.termination == Termination::kMaxIterations && result.iterations < options.max_iterations)
    result.termination = Termination::kTimeLimit;  // Ceres' NO_CONVERGENCE covers both limits
  result.tolerance = tolerance;
  result.modelled = blocks.modelled;
  result.full = blocks.full;
  char buffer[300];
  std::snprintf(buffer, sizeof(buffer), "%s: EL residual %.3g (tolerance %.3g); ceres: %s",
                result.converged ? "converged" : "not converged", result.el, tolerance,
                summary.message.c_str());
  result.message = buffer;
  return result;
}

// The tolerance on the Euler-Lagrange residual: relative to its value at the linear
// blend of the end shapes (a scale of the problem that does not depend on how good
// the initial path is), with an absolute floor. Where the linear blend nearly
// collapses a triangle (kDegenerateBlendAreaRatio) its residual measures the membrane
// barrier, not the problem (1e30 on a cylinder twisted by 2 pi), and the rigid blend
// stands in for it.
double Tolerance(const Topology& topology, const Material& material, const InterpolationOptions& options,
                 const Path& path) {
  const int num_steps = static_cast<int>(path.size()) - 1;
  const Positions& a = path.front();
  const Positions& b = path.back();
  Path linear(num_steps + 1);
  if (LinearBlendAreaRatio(topology, a, b, num_steps) < kDegenerateBlendAreaRatio) {
    linear = RigidBlendPath(topology, a, b, num_steps, options.fixed.mask);
  } else {
    for (int k = 0; k <= num_steps; ++k) linear[k] = Blend(a, b, double(k) / num_steps);
  }
  PlaceFixedVertices(options.fixed.mask, &linear);
  const double el = PathEulerLagrangeResidual(topology, linear, material, options.fixed.mask, options.num_threads);
  return std::max(options.relative_tolerance * el, options.absolute_tolerance);
}

// `cache` (may be null): kept Newton structure (path_newton.h).
SolveResult SolvePath(const Topology& topology, const Material& material, const InterpolationOptions& options,
                      Path* path, internal::PathNewtonCache* cache = nullptr) {
  if (path->size() < 3) {
    SolveResult result;
    result.converged = true;
    result.message = "no inner shape (K = 1)";
    return result;
  }
  const double tolerance = Tolerance(topology, material, options, *path);
  return options.solver == InterpolationSolver::kNewton
             ? SolvePathNewton(topology, material, options, tolerance, path, cache)
             : SolvePathCeres(topology, material, options, options.continue_to_rounding_floor ? 0.0 : tolerance, path);
}

// The paper's initial path: A, ..., A, B, then Gauss-Seidel sweeps that replace each
// inner shape by the geodesic midpoint of its neighbours, odd shapes first.
void PaperScheme(const Topology& topology, const Material& material, const InterpolationOptions& options, int sweeps,
                 Path* path) {
  const int num_steps = static_cast<int>(path->size()) - 1;
  for (int k = 1; k < num_steps; ++k) (*path)[k] = path->front();
  PlaceFixedVertices(options.fixed.mask, path);
  InterpolationOptions local = options;
  local.progress = nullptr;
  local.continue_to_rounding_floor = false;
  for (int sweep = 0; sweep < sweeps; ++sweep) {
    for (int parity : {1, 0}) {
      for (int k = 1; k < num_steps; ++k) {
        if (k % 2 != parity) continue;
        Path triple = {(*path)[k - 1], (*path)[k], (*path)[k + 1]};
        SolvePath(topology, material, local, &triple);
        (*path)[k] = triple[1];
      }
    }
  }
}

// InitialPath::kElasticAverages: s_k = argmin_s (1 - k/K) W[A, s] + k/K W[B, s], each
// from s_{k-1}, or from the rigid blend's s_k where `path` is that (the averages
// walking from A towards a shape turned far from it would pass the collapse of the
// linear blend), solved loosely (an initial guess only); an average that does not
// converge keeps its last iterate, which the path solve corrects.
void ElasticAverages(const Topology& topology, const Material& material, const InterpolationOptions& options,
                     bool from_path, Path* path, InterpolationReport* work) {
  const int num_steps = static_cast<int>(path->size()) - 1;
  MeanOptions mean;
  internal::CopySharedOptions(options, &mean);
  mean.linear_solver = options.linear_solver;
  mean.relative_tolerance = std::max(options.relative_tolerance, kMidpointRelativeTolerance);
  mean.max_iterations = options.max_iterations;
  const std::vector<Positions> ends = {path->front(), path->back()};
  for (int k = 1; k < num_steps; ++k) {
    mean.weights = {1.0 - double(k) / num_steps, double(k) / num_steps};
    mean.initial_mean = from_path ? (*path)[k] : (*path)[k - 1];
    MeanReport report;
    (*path)[k] = ElasticAverage(topology, ends, material, mean, &report);
    work->coarse_iterations += report.iterations;
  }
  if (options.progress)
    options.progress("initial path: elastic averages of A and B (" + std::to_string(work->coarse_iterations) +
                     " iterations)");
}

// The path InitialPath::kLinear, kRigidBlend and kElasticAverages start from: the
// linear blend, or the rigid blend where asked for or where the linear blend shrinks a
// triangle below kCollapsedBlendAreaRatio. `rigid` (may be null): which it is.
Path BlendedPath(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                 const InterpolationOptions& options, bool* rigid = nullptr) {
  const bool automatic =
      options.initial_path == InitialPath::kLinear || options.initial_path == InitialPath::kElasticAverages;
  const bool use_rigid = options.initial_path == InitialPath::kRigidBlend ||
                         (automatic && LinearBlendAreaRatio(topology, a, b, num_steps) < kCollapsedBlendAreaRatio);
  if (rigid) *rigid = use_rigid;
  if (use_rigid) {
    if (options.progress && automatic)
      options.progress("initial path: the linear blend collapses a triangle, starting from the rigid blend");
    return RigidBlendPath(topology, a, b, num_steps, options.fixed.mask);
  }
  Path path(num_steps + 1);
  for (int k = 0; k <= num_steps; ++k) path[k] = Blend(a, b, double(k) / num_steps);
  return path;
}

// The initial path of a K-step solve from the K/2-step geodesic: its shapes at the even
// indices and, between them, the geodesic midpoints of each pair of neighbours.
// `cache`: the midpoint solves' Newton structure (they share it, 1 inner shape each).
Path RefineByMidpoints(const Topology& topology, const Material& material, const InterpolationOptions& options,
                       const Path& coarse, InterpolationReport* work, internal::PathNewtonCache* cache) {
  const int coarse_steps = static_cast<int>(coarse.size()) - 1;
  Path path(2 * coarse_steps + 1);
  const Clock::time_point start = Clock::now();
  InterpolationOptions local = options;
  local.progress = nullptr;
  local.coarse_to_fine = false;
  local.continue_to_rounding_floor = false;
  // An initial guess only: the K-step solve corrects it at a fraction of the cost.
  local.relative_tolerance = std::max(options.relative_tolerance, kMidpointRelativeTolerance);
  for (int j = 0; j <= coarse_steps; ++j) path[2 * j] = coarse[j];
  for (int j = 0; j < coarse_steps; ++j) {
    Path triple = BlendedPath(topology, coarse[j], coarse[j + 1], 2, local);
    local.time_limit_seconds = internal::TimeLeft(options, start);
    const SolveResult r = SolvePath(topology, material, local, &triple, cache);
    work->coarse_iterations += r.iterations;
    work->seconds_derivatives += r.seconds_derivatives;
    work->seconds_linear_solves += r.seconds_linear_solves;
    work->seconds_line_search += r.seconds_line_search;
    path[2 * j + 1] = triple[1];
  }
  return path;
}

// The continuation levels and factor kAutomaticContinuation stands for.
void ChooseContinuation(const Topology& topology, const Positions& a, const Material& material,
                        InterpolationOptions* options) {
  if (options->continuation_levels != InterpolationOptions::kAutomaticContinuation) return;
  options->continuation_levels = 0;
  if (material.bending_weight <= 0.0 || topology.edges.empty()) return;
  const double rho = StiffnessRatio(topology, a, material);
  // Bending-dominated: softer shells (continuation with factor 0.1) give no better
  // start, their geodesics compress the shell less, and they measured slower than
  // Newton from the elastic averages, which reaches the geodesic of a rolled plate
  // (K = 2) in tens of iterations where the linear blend needs hundreds.
  if (rho > kBendingDominated) {
    if (options->initial_path == InitialPath::kLinear) options->initial_path = InitialPath::kElasticAverages;
  } else if (rho < kMembraneDominated) {
    options->continuation_factor = 10.0;
    options->continuation_levels = std::min(4, static_cast<int>(std::ceil(std::log10(kMembraneDominated / rho))));
  }
}

}  // namespace

namespace internal {

Path Interpolate(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                 const Material& material, InterpolationOptions options, InterpolationReport* report,
                 PathNewtonCache* cache) {
  const Clock::time_point start = Clock::now();
  material.Validate();
  CheckInput(topology, a, b, num_steps, options);
  const int levels =
      options.levels == InterpolationOptions::kAutomaticLevels ? AutomaticLevels(topology.num_vertices) : options.levels;
  // Every solve below (coarse to fine in K, continuation) is on this mesh alone.
  options.levels = 1;
  if (levels > 1 && options.initial_guess.empty()) {
    HierarchyOptions hierarchy_options;
    hierarchy_options.num_levels = levels;
    MeshHierarchy hierarchy = BuildMeshHierarchy(topology, {a, b}, options.fixed, hierarchy_options);
    const double seconds_hierarchy = SecondsSince(start);
    if (options.progress) {
      char line[160];
      std::snprintf(line, sizeof(line), "multiresolution: %zu levels (%.2f s to build)", hierarchy.levels.size(),
                    seconds_hierarchy);
      options.progress(line);
    }
    options.time_limit_seconds = TimeLeft(options, start);
    const Path path = InterpolateOnHierarchy(std::move(hierarchy), num_steps, material, options, report);
    if (report) {
      report->seconds_hierarchy = seconds_hierarchy;
      report->seconds = SecondsSince(start);
    }
    return path;
  }
  ChooseContinuation(topology, a, material, &options);
  Path path(num_steps + 1);
  InterpolationReport work;  // the share of continuation, coarse levels and midpoints
  auto add_work = [&work]() { work.coarse_iterations += work.iterations; };
  if (!options.initial_guess.empty()) {
    if (static_cast<int>(options.initial_guess.size()) != num_steps + 1)
      throw Error("interpolation: the initial guess has " + std::to_string(options.initial_guess.size()) +
                  " shapes for K + 1 = " + std::to_string(num_steps + 1));
    for (const Positions& shape : options.initial_guess)
      if (shape.rows() != topology.num_vertices || !shape.allFinite())
        throw Error("interpolation: every shape of the initial guess needs " + std::to_string(topology.num_vertices) +
                    " finite vertices");
    path = std::move(options.initial_guess);  // (options is this call's own)
    path.front() = a;
    path.back() = b;
  } else if (options.continuation_levels > 0 && material.bending_weight > 0.0) {
    // The geodesic for a stiffer shell (itself by continuation) seeds this one.
    Material stiffer = material;
    stiffer.bending_weight *= options.continuation_factor;
    InterpolationOptions stiffer_options = options;
    stiffer_options.continuation_levels = options.continuation_levels - 1;
    stiffer_options.time_limit_seconds = TimeLeft(options, start);
    stiffer_options.relative_tolerance = std::max(options.relative_tolerance, kCoarseRelativeTolerance);
    stiffer_options.continue_to_rounding_floor = false;
    if (options.progress) {
      char line[120];
      std::snprintf(line, sizeof(line), "continuation: solving with bending weight %.3g", stiffer.bending_weight);
      options.progress(line);
    }
    path = shellspace::Interpolate(topology, a, b, num_steps, stiffer, stiffer_options, &work);
    add_work();
  } else if (options.coarse_to_fine && num_steps >= 4 && num_steps % 2 == 0) {
    if (options.progress) options.progress("coarse to fine: solving with K = " + std::to_string(num_steps / 2));
    InterpolationOptions coarse_options = options;
    coarse_options.relative_tolerance = std::max(options.relative_tolerance, kCoarseRelativeTolerance);
    coarse_options.continue_to_rounding_floor = false;
    coarse_options.time_limit_seconds = TimeLeft(options, start);
    // For K = 4 the coarse solve and the midpoints all have one inner shape: one
    // Newton structure serves them.
    PathNewtonCache coarse_cache;
    const Path coarse = Interpolate(topology, a, b, num_steps / 2, material, coarse_options, &work, &coarse_cache);
    add_work();
    InterpolationOptions midpoint_options = options;
    midpoint_options.time_limit_seconds = TimeLeft(options, start);
    path = RefineByMidpoints(topology, material, midpoint_options, coarse, &work, &coarse_cache);
    if (options.progress) options.progress("coarse to fine: midpoints inserted, solving with K = " + std::to_string(num_steps));
  } else {
    bool rigid = false;
    path = BlendedPath(topology, a, b, num_steps, options, &rigid);
    if (options.initial_path == InitialPath::kPaperScheme) PaperScheme(topology, material, options, 2, &path);
    if (options.initial_path == InitialPath::kElasticAverages)
      ElasticAverages(topology, material, options, rigid, &path, &work);
  }
  PlaceFixedVertices(options.fixed.mask, &path);
  options.time_limit_seconds = TimeLeft(options, start);
  SolveResult result = SolvePath(topology, material, options, &path, cache);
  if (result.termination == Termination::kTimeLimit && result.iterations == 0 && work.coarse_iterations > 0)
    result.message += "; the time went to the " + std::to_string(work.coarse_iterations) +
                      " iterations of continuation, coarse levels and midpoints before the last solve";
  if (report) {
    const PathEnergySummary summary = EvaluatePathEnergy(topology, path, material, options.num_threads);
    report->converged = result.converged;
    report->termination = result.termination;
    report->message = result.message;
    if (!result.converged)
      report->message += SliverNote(topology, a, b) + RegimeNote(topology, a, b, path, material,
                                                                 result.indefinite_iterations, result.iterations);
    report->iterations = result.iterations;
    report->initial_el_residual = result.initial_el;
    report->tolerance = result.tolerance;
    // The defined quantity (the solvers' own assembly agrees to rounding).
    report->el_residual = PathEulerLagrangeResidual(topology, path, material, options.fixed.mask, options.num_threads);
    report->path_energy = summary.energy;
    report->length = summary.length;
    report->steps = summary.steps;
    report->seconds = SecondsSince(start);
    report->seconds_derivatives = work.seconds_derivatives + result.seconds_derivatives;
    report->seconds_linear_solves = work.seconds_linear_solves + result.seconds_linear_solves;
    report->seconds_line_search = work.seconds_line_search + result.seconds_line_search;
    report->coarse_iterations = work.coarse_iterations;
    report->modelled = result.modelled;
    report->full = result.full;
  }
  return path;
}

}  // namespace internal

int AutomaticLevels(int num_vertices) {
  const double coarsest = InterpolationOptions::kMultiresolutionMinVertices / 4.0;
  int levels = 1;
  for (double n = num_vertices; n / 4.0 >= coarsest; n /= 4.0) ++levels;
  return levels;
}

Path Interpolate(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                 const Material& material, const InterpolationOptions& options, InterpolationReport* report) {
  return internal::Interpolate(topology, a, b, num_steps, material, options, report, nullptr);
}

}  // namespace shellspace
