// The extrapolation step and shooting (shellspace/extrapolation.h): the predictor, the
// choice among the step's solvers (solvers/anderson.h, solvers/extrapolation_newton.h,
// calculus/extrapolation_ceres.h) on the system of model/system_evaluator.h, and the
// steps of a shot path sharing one structure and one metric factorization.
#include "shellspace/extrapolation.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <Eigen/SparseCore>

#include "calculus/extrapolation_ceres.h"
#include "core/triangle_geometry.h"
#include "core/parallel.h"
#include "linalg/fill_ordering.h"
#include "linalg/serial_threads.h"
#include "model/model_reduction.h"
#include "model/system_evaluator.h"
#include "model/system_structure.h"
#include "multires/prolongation.h"
#include "shellspace/mesh_hierarchy.h"
#include "shellspace/gauge.h"
#include "shellspace/metric.h"
#include "solvers/anderson.h"
#include "solvers/metric_cholesky.h"
#include "solvers/extrapolation_newton.h"
#include "solvers/reduced_system.h"

namespace shellspace {
namespace {

using internal::Clock;
using internal::ElementGraph;
using internal::MetricFactorization;
using internal::SecondsSince;
using internal::SystemEvaluator;
using internal::SystemStructure;

void CheckShape(const Topology& topology, const Positions& shape, const std::string& name) {
  if (shape.rows() != topology.num_vertices)
    throw Error("extrapolation: " + name + " has " + std::to_string(shape.rows()) + " vertices, the topology " +
                std::to_string(topology.num_vertices));
  if (!shape.allFinite()) throw Error("extrapolation: " + name + " has non-finite coordinates");
}

// The elements a step needs: with fixed vertices, those touching a free one.
internal::ActiveModel ActiveModelOf(const Topology& topology, const Material& material,
                                    const std::vector<bool>& fixed) {
  return internal::FindActiveModel(topology, fixed, true, material.bending_weight > 0.0);
}

void CheckOptions(const Topology& topology, const ExtrapolationOptions& options) {
  options.fixed.Validate(topology.num_vertices, "extrapolation");
  if (!(options.relative_tolerance >= 0.0) || !(options.absolute_tolerance >= 0.0) ||
      !std::isfinite(options.relative_tolerance) || !std::isfinite(options.absolute_tolerance))
    throw Error("extrapolation: tolerances must be finite and >= 0");
  if (options.max_iterations < 1) throw Error("extrapolation: max_iterations must be >= 1");
  if (options.max_quasi_newton_iterations < 0) throw Error("extrapolation: max_quasi_newton_iterations must be >= 0");
  if (options.levels < 1 && options.levels != InterpolationOptions::kAutomaticLevels)
    throw Error("extrapolation: levels must be >= 1 or automatic, got " + std::to_string(options.levels));
}

// `start` moved rigidly, per mesh component, onto the gauge `dofs` chose on the
// predictor (A onto A, B onto the line AB, C into the plane ABC, as gauge.h's
// construction), then every constrained vertex projected onto its subspace through
// the predictor (which also places fixed vertices where the predictor has them), so
// that the solve from it reaches the root the predictor's gauge selects.
Positions OntoGauge(const Topology& topology, const VertexDofs& dofs, const Positions& predictor,
                    const Positions& start) {
  Positions out = start;
  for (int component = 0; component < static_cast<int>(dofs.gauge_vertices.size()); ++component) {
    const std::array<int, 3>& abc = dofs.gauge_vertices[component];
    if (abc[0] < 0 || abc[1] < 0 || abc[2] < 0) continue;
    const Eigen::Vector3d pa = predictor.row(abc[0]).transpose(), sa = start.row(abc[0]).transpose();
    const Eigen::Vector3d pb = predictor.row(abc[1]).transpose() - pa, sb = start.row(abc[1]).transpose() - sa;
    const Eigen::Vector3d pc = predictor.row(abc[2]).transpose() - pa, sc = start.row(abc[2]).transpose() - sa;
    const Eigen::Matrix3d turn = Eigen::Quaterniond::FromTwoVectors(sb, pb).toRotationMatrix();
    // About the line AB: the components of C across it onto each other.
    const Eigen::Vector3d axis = pb.normalized();
    const Eigen::Vector3d from = turn * sc - axis.dot(turn * sc) * axis, to = pc - axis.dot(pc) * axis;
    const double angle = std::atan2(axis.dot(from.cross(to)), from.dot(to));
    const Eigen::Matrix3d rotation = Eigen::AngleAxisd(angle, axis).toRotationMatrix() * turn;
    if (!rotation.allFinite()) continue;
    for (int v = 0; v < topology.num_vertices; ++v)
      if (topology.vertex_component[v] == component)
        out.row(v) = (pa + rotation * (start.row(v).transpose() - sa)).transpose();
  }
  for (int v = 0; v < topology.num_vertices; ++v)
    if (dofs.dims[v] < 3) {
      const Eigen::Vector3d y = predictor.row(v).transpose(), offset = out.row(v).transpose() - y;
      Eigen::Vector3d x = y;
      for (int i = 0; i < dofs.dims[v]; ++i) x += dofs.basis[v].col(i).dot(offset) * dofs.basis[v].col(i);
      out.row(v) = x.transpose();
    }
  return out;
}

// Why a step that did not converge may have no root within reach, for its message:
// the returned iterate shrinks a triangle far below its area in s_k (the log-det
// barrier stiffens as a triangle degenerates, and Newton's steps shorten), or "".
std::string CompressionNote(const Topology& topology, const Positions& current, const Positions& y) {
  constexpr double kCompressed = 0.1;
  double worst = kCompressed;
  int worst_face = -1;
  for (int f = 0; f < topology.num_faces(); ++f) {
    const double ratio = internal::TriangleArea(topology, y, f) / internal::TriangleArea(topology, current, f);
    if (ratio < worst) worst = ratio, worst_face = f;
  }
  if (worst_face < 0) return "";
  return "; its last iterate shrinks triangle " + std::to_string(worst_face) + " to " + internal::Format("%.2g", worst) +
         " of its area in s_k, towards a degenerate shape";
}

// One step with a prepared structure (shared by shooting), from the predictor or, if
// `start` is given and its |F|_inf is below the predictor's, from `start` moved onto
// the predictor's gauge (OntoGauge); `start_fallback` says why a given start was not
// used where the caller already knows (a coarse level failed: start is null).
Positions Step(const Topology& topology, const SystemStructure& structure, MetricFactorization* cholesky,
               const Positions& previous, const Positions& current, const Material& material,
               const ExtrapolationOptions& options, ExtrapolationReport* report, const Positions* start = nullptr,
               const std::string& start_fallback = "") {
  const auto start_time = Clock::now();
  *report = ExtrapolationReport();
  SystemEvaluator evaluator(&structure, material, options.num_threads, options.jacobian_source);
  evaluator.SetStep(previous, current);

  // Predictor s_k + beta (s_k - s_{k-1}), fixed vertices where fixed.motion puts them
  // (s_k or 2 s_k - s_{k-1}, whatever beta); beta halved while F is not finite there
  // (a degenerate triangle).
  constexpr int kMaxPredictorHalvings = 20;
  Positions y;
  double beta = 1.0;
  for (int halving = 0;; ++halving, beta *= 0.5) {
    if (halving > kMaxPredictorHalvings) beta = 0.0;
    y = current + beta * (current - previous);
    for (int v = 0; v < topology.num_vertices; ++v)
      if (options.fixed.IsFixed(v)) {
        y.row(v) = current.row(v);
        if (options.fixed.motion == FixedMotion::kLinear) y.row(v) += current.row(v) - previous.row(v);
      }
    if (evaluator.Evaluate(y.data(), false)) break;
    if (beta == 0.0) throw Error("extrapolation: F is not finite at s_k");
  }
  report->predictor_scale = beta;
  report->initial_residual = report->residual = internal::ResidualNorm(evaluator.residual(), options.fixed.mask);
  report->residual_history.push_back(report->residual);
  report->tolerance = std::max(options.relative_tolerance * report->initial_residual, options.absolute_tolerance);
  const VertexDofs dofs = ChooseVertexDofs(topology, y, options.fixed.mask);
  report->start_fallback = start_fallback;
  if (start) {
    Positions aligned = OntoGauge(topology, dofs, y, *start);
    const bool finite = aligned.allFinite() && evaluator.Evaluate(aligned.data(), false);
    const double residual =
        finite ? internal::ResidualNorm(evaluator.residual(), options.fixed.mask) : std::nan("");
    if (finite && residual < report->residual) {
      y = std::move(aligned);
      report->residual = residual;
      report->residual_history.push_back(residual);
      report->prolonged_start = true;
    } else {
      char line[160];
      if (finite)
        std::snprintf(line, sizeof(line), "the prolonged start's |F|_inf %.3g is not below the predictor's %.3g",
                      residual, report->residual);
      else
        std::snprintf(line, sizeof(line), "F is not finite at the prolonged start (a degenerate triangle)");
      report->start_fallback = line;
      // The solvers take F as evaluated at their start.
      evaluator.Evaluate(y.data(), false);
    }
  }
  report->start_residual = report->residual;
  if (report->residual <= report->tolerance) {
    report->converged = true;
    report->termination = Termination::kConverged;
    report->message = "converged (at the predictor)";
  } else if (options.solver == ExtrapolationSolver::kQuasiNewton) {
    bool factorized = false;
    if (!internal::SolveMetricAnderson(topology, current, options.fixed.mask, dofs, options, &evaluator, cholesky, &y,
                                       report, &factorized)) {
      report->fallback = report->message;
      report->message.clear();
      // Newton-Krylov where the metric is a usable preconditioner, then the LU.
      const bool krylov = factorized && internal::SolveNewtonKrylov(topology, current, options.fixed.mask, dofs,
                                                                    options, &evaluator, cholesky, &y, report);
      if (!krylov) {
        if (factorized) report->fallback += "; Newton-Krylov: " + report->message;
        report->message.clear();
        internal::SolveNewtonLu(topology, current, options.fixed.mask, dofs, options, &evaluator, &y, report);
        if (!report->converged) report->message = "Newton with LU " + report->message + ", after " + report->fallback;
      }
    }
  } else if (options.solver == ExtrapolationSolver::kNewtonLU) {
    internal::SolveNewtonLu(topology, current, options.fixed.mask, dofs, options, &evaluator, &y, report);
  } else {
    internal::SolveStepCeres(options.fixed.mask, dofs, options, &evaluator, &y, report);
  }
  if (!report->converged) report->message += CompressionNote(topology, current, y);
  // Converged above the requested tolerance: within the rounding floor that raised it.
  if (report->converged &&
      report->residual > std::max(options.relative_tolerance * report->initial_residual, options.absolute_tolerance))
    report->termination = Termination::kRoundingFloor;
  report->seconds_derivatives = evaluator.seconds();
  report->seconds = SecondsSince(start_time);
  return y;
}

}  // namespace

namespace {
// `options`, once the material and the options are checked (throws Error).
const ExtrapolationOptions& Checked(const Topology& topology, const Material& material,
                                    const ExtrapolationOptions& options) {
  material.Validate();
  CheckOptions(topology, options);
  return options;
}
}  // namespace

struct Extrapolator::Impl {
  Impl(const Topology& topology, const Material& material, const ExtrapolationOptions& options)
      : topology(topology),
        material(material),
        options(Checked(topology, material, options)),
        model(ActiveModelOf(topology, material, options.fixed.mask)),
        structure(topology, model),
        cholesky(internal::CholeskyOrderingOf(options.ordering == FillOrdering::kAutomatic ? FillOrdering::kMetis
                                                                                         : options.ordering),
                 options.num_threads),
        levels(options.levels == InterpolationOptions::kAutomaticLevels ? 1 : options.levels) {}
  ~Impl();
  Positions Solve(const Positions& previous, const Positions& current, ExtrapolationReport* report,
                  const Positions* start = nullptr, const std::string& start_fallback = "") {
    return shellspace::Step(topology, structure, &cholesky, previous, current, material, options, report, start,
                            start_fallback);
  }
  // The hierarchy of (previous, current) and the coarse levels' extrapolators.
  void BuildHierarchy(const Positions& previous, const Positions& current);
  Positions MultiresolutionStep(const Positions& previous, const Positions& current, ExtrapolationReport* report);
  // The start on `level` from the next coarser level's root: the linear predictor
  // 2 s_k - s_{k-1} plus the coarse root's correction of the coarse linear predictor,
  // extended to this level (Prolongation::Extend). The predictor carries the fine
  // detail, the coarse step corrects its smooth part.
  Positions Corrected(int level, const Positions& previous, const Positions& current, const Positions& coarse_root,
                      const Positions& coarse_previous, const Positions& coarse_current) const;

  const Topology& topology;
  Material material;
  ExtrapolationOptions options;
  internal::ActiveModel model;
  SystemStructure structure;
  MetricFactorization cholesky;
  int levels;  // options.levels resolved
  struct Multiresolution;
  std::unique_ptr<Multiresolution> multiresolution;  // built at the first step
};

struct Extrapolator::Impl::Multiresolution {
  // The levels' topologies, which the members below refer to (shapes dropped).
  MeshHierarchy hierarchy;
  // prolongations[l]: from level l + 1 to level l.
  std::vector<std::unique_ptr<internal::Prolongation>> prolongations;
  // coarse[l] for l >= 1 (coarse[0] empty: the input level is the Impl itself).
  std::vector<std::unique_ptr<Impl>> coarse;
  double seconds = 0.0;  // building all of it
  std::string failure;   // why there is no hierarchy (BuildMeshHierarchy threw)
};

Extrapolator::Impl::~Impl() = default;

void Extrapolator::Impl::BuildHierarchy(const Positions& previous, const Positions& current) {
  const auto start = Clock::now();
  multiresolution = std::make_unique<Multiresolution>();
  Multiresolution& m = *multiresolution;
  HierarchyOptions hierarchy_options;
  hierarchy_options.num_levels = levels;
  m.hierarchy = BuildMeshHierarchy(topology, {previous, current}, options.fixed, hierarchy_options);
  const int num_levels = static_cast<int>(m.hierarchy.levels.size());
  m.coarse.resize(num_levels);
  for (int l = 0; l + 1 < num_levels; ++l)
    m.prolongations.push_back(std::make_unique<internal::Prolongation>(
        m.hierarchy.levels[l].topology, m.hierarchy.levels[l + 1], m.hierarchy.levels[l].shapes[0]));
  for (int l = 1; l < num_levels; ++l) {
    ExtrapolationOptions coarse = options;
    coarse.levels = 1;
    coarse.fixed = m.hierarchy.levels[l].fixed;
    coarse.relative_tolerance = std::max(options.relative_tolerance, internal::kCoarseLevelRelativeTolerance);
    coarse.progress = nullptr;
    m.coarse[l] = std::make_unique<Impl>(m.hierarchy.levels[l].topology, material, coarse);
  }
  for (MeshLevel& level : m.hierarchy.levels) std::vector<Positions>().swap(level.shapes);
  m.seconds = SecondsSince(start);
}

Positions Extrapolator::Impl::Corrected(int level, const Positions& previous, const Positions& current,
                                        const Positions& coarse_root, const Positions& coarse_previous,
                                        const Positions& coarse_current) const {
  const Positions coarse_correction = coarse_root - (2.0 * coarse_current - coarse_previous);
  return 2.0 * current - previous + multiresolution->prolongations[level]->Extend(coarse_correction);
}

Positions Extrapolator::Impl::MultiresolutionStep(const Positions& previous, const Positions& current,
                                                  ExtrapolationReport* report) {
  const auto start = Clock::now();
  Multiresolution& m = *multiresolution;
  const int num_levels = static_cast<int>(m.hierarchy.levels.size());
  std::vector<ExtrapolationReport::Level> entries(num_levels);
  // s_{k-1} and s_k on every level: the restrictions of the fine ones.
  std::vector<Positions> previous_on(num_levels), current_on(num_levels);
  for (int l = 1; l < num_levels; ++l) {
    previous_on[l] = m.prolongations[l - 1]->Restrict(l == 1 ? previous : previous_on[l - 1]);
    current_on[l] = m.prolongations[l - 1]->Restrict(l == 1 ? current : current_on[l - 1]);
  }
  Positions root;
  std::string failure;
  for (int l = num_levels - 1; l >= 1 && failure.empty(); --l) {
    const auto level_start = Clock::now();
    ExtrapolationReport::Level& entry = entries[l];
    entry.vertices = m.hierarchy.levels[l].topology.num_vertices;
    const std::string where = "level " + std::to_string(num_levels - l) + " of " + std::to_string(num_levels) + " (" +
                              std::to_string(entry.vertices) + " vertices)";
    try {
      Positions from;
      if (root.size() > 0) from = Corrected(l, previous_on[l], current_on[l], root, previous_on[l + 1], current_on[l + 1]);
      ExtrapolationReport r;
      Positions next = m.coarse[l]->Solve(previous_on[l], current_on[l], &r, root.size() > 0 ? &from : nullptr);
      entry.iterations = r.iterations;
      entry.residual = r.residual;
      entry.tolerance = r.tolerance;
      entry.converged = r.converged;
      if (r.converged)
        root = std::move(next);
      else
        failure = where + " did not converge: " + r.message;
    } catch (const Error& error) {
      failure = where + ": " + error.what();
    }
    entry.seconds = SecondsSince(level_start);
  }
  const auto fine_start = Clock::now();
  Positions next;
  if (failure.empty()) {
    const Positions from = Corrected(0, previous, current, root, previous_on[1], current_on[1]);
    next = Solve(previous, current, report, &from);
  } else {
    next = Solve(previous, current, report, nullptr, failure);
  }
  entries[0].vertices = topology.num_vertices;
  entries[0].iterations = report->iterations;
  entries[0].residual = report->residual;
  entries[0].tolerance = report->tolerance;
  entries[0].converged = report->converged;
  entries[0].seconds = SecondsSince(fine_start);
  report->levels = std::move(entries);
  report->seconds = SecondsSince(start);
  return next;
}

Extrapolator::Extrapolator(const Topology& topology, const Material& material, const ExtrapolationOptions& options)
    : impl_(std::make_unique<Impl>(topology, material, options)) {}

Extrapolator::~Extrapolator() = default;

const ExtrapolationOptions& Extrapolator::options() const { return impl_->options; }

ModelSize Extrapolator::modelled() const {
  const internal::ActiveModel& model = impl_->model;
  return {3LL * model.num_free_vertices, model.num_referenced_vertices, static_cast<long long>(model.faces.size()),
          static_cast<long long>(model.hinges.size())};
}

ModelSize Extrapolator::full() const {
  const Topology& topology = impl_->topology;
  return {3LL * topology.num_vertices, topology.num_vertices, topology.num_faces(),
          impl_->material.bending_weight > 0.0 ? static_cast<long long>(topology.hinges.size()) : 0};
}

Positions Extrapolator::Step(const Positions& previous, const Positions& current, ExtrapolationReport* report) {
  CheckShape(impl_->topology, previous, "s_{k-1}");
  CheckShape(impl_->topology, current, "s_k");
  ExtrapolationReport local;
  ExtrapolationReport* out = report ? report : &local;
  internal::SerialBlas serial_blas(impl_->options.num_threads);
  double seconds_hierarchy = 0.0;
  if (impl_->levels > 1 && !impl_->multiresolution) {
    try {
      impl_->BuildHierarchy(previous, current);
      seconds_hierarchy = impl_->multiresolution->seconds;
    } catch (const Error& error) {
      // Steps without a hierarchy are single-level steps, and say why.
      impl_->multiresolution = std::make_unique<Impl::Multiresolution>();
      impl_->multiresolution->failure = std::string("no mesh hierarchy: ") + error.what();
    }
  }
  if (!impl_->multiresolution || impl_->multiresolution->hierarchy.levels.size() < 2)
    return impl_->Solve(previous, current, out, nullptr,
                        impl_->multiresolution ? impl_->multiresolution->failure : std::string());
  Positions next = impl_->MultiresolutionStep(previous, current, out);
  out->seconds_hierarchy = seconds_hierarchy;
  out->seconds += seconds_hierarchy;
  return next;
}

Positions ExtrapolateStep(const Topology& topology, const Positions& previous, const Positions& current,
                          const Material& material, const ExtrapolationOptions& options,
                          ExtrapolationReport* report) {
  // One step: the ordering is computed for one factorization; AMD's is the cheapest.
  ExtrapolationOptions single = options;
  if (single.ordering == FillOrdering::kAutomatic) single.ordering = FillOrdering::kAmd;
  Extrapolator extrapolator(topology, material, single);
  return extrapolator.Step(previous, current, report);
}

Path Shoot(const Topology& topology, const Positions& s0, const Positions& s1, int num_steps,
           const Material& material, const ExtrapolationOptions& options, ShootingReport* report) {
  const auto start = Clock::now();
  material.Validate();
  CheckShape(topology, s0, "s_0");
  CheckShape(topology, s1, "s_1");
  CheckOptions(topology, options);
  if (num_steps < 1) throw Error("extrapolation: the number of steps must be >= 1, got " + std::to_string(num_steps));
  ShootingReport local;
  ShootingReport& out = report ? *report : local;
  out = ShootingReport();
  out.initial_energy = ElasticEnergy(topology, s0, s1, material);
  if (!std::isfinite(out.initial_energy.total))
    throw Error("extrapolation: W[s_0, s_1] is not finite (degenerate triangle in s_1)");
  // Its ordering and analysis serve every step: METIS's fewer flops pay for its cost.
  Extrapolator extrapolator(topology, material, options);
  out.modelled = extrapolator.modelled();
  out.full = extrapolator.full();
  Path path = {s0, s1};
  out.converged = true;
  out.message = "converged";
  for (int step = 1; step <= num_steps; ++step) {
    ShootingStep record;
    record.shape = step + 1;
    Positions next = extrapolator.Step(path[step - 1], path[step], &record.solve);
    record.energy = ElasticEnergy(topology, path[step], next, material);
    out.steps.push_back(record);
    if (options.progress) {
      char line[256];
      std::snprintf(line, sizeof(line),
                    "step %d/%d: s_%d  W membrane %.6g bending %.6g  iterations %d  residual %.3g  %.3f s%s", step,
                    num_steps, step + 1, record.energy.membrane, record.energy.bending, record.solve.iterations,
                    record.solve.residual, record.solve.seconds, record.solve.converged ? "" : "  NOT CONVERGED");
      options.progress(line);
    }
    if (!record.solve.converged) {
      out.converged = false;
      out.termination = record.solve.termination;
      out.message = "step " + std::to_string(step) + " (s_" + std::to_string(step + 1) +
                    ") did not converge: " + record.solve.message;
      break;
    }
    path.push_back(std::move(next));
  }
  out.seconds = SecondsSince(start);
  return path;
}

Path Exponential(const Topology& topology, const Positions& s0, const Positions& velocity, int num_steps,
                 const Material& material, const ExtrapolationOptions& options, ShootingReport* report) {
  CheckShape(topology, s0, "s_0");
  CheckShape(topology, velocity, "the velocity");
  if (num_steps < 1) throw Error("extrapolation: the number of steps must be >= 1, got " + std::to_string(num_steps));
  const Positions s1 = s0 + velocity / static_cast<double>(num_steps);
  if (num_steps > 1) return Shoot(topology, s0, s1, num_steps - 1, material, options, report);
  material.Validate();
  if (report) {
    *report = ShootingReport();
    report->initial_energy = ElasticEnergy(topology, s0, s1, material);
    report->converged = true;
    report->message = "converged (no extrapolation step for K = 1)";
  }
  return {s0, s1};
}

Positions Logarithm(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                    const Material& material, const InterpolationOptions& options, InterpolationReport* report,
                    Path* path) {
  CheckShape(topology, a, "s_A");
  CheckShape(topology, b, "s_B");
  if (num_steps < 1) throw Error("logarithm: the number of steps must be >= 1, got " + std::to_string(num_steps));
  Path geodesic = Interpolate(topology, a, b, num_steps, material, options, report);
  const Positions velocity = static_cast<double>(num_steps) * (geodesic[1] - geodesic[0]);
  if (path) *path = std::move(geodesic);
  return velocity;
}

namespace {

Eigen::SparseMatrix<double> BlocksToSparse(const SystemStructure& structure, const SystemEvaluator& evaluator,
                                           double scale) {
  std::vector<Eigen::Triplet<double>> triplets;
  triplets.reserve(evaluator.blocks().size());
  const ElementGraph& graph = structure.graph();
  for (int a = 0; a < graph.num_vertices(); ++a)
    for (int slot = 0; slot < graph.num_neighbours(a); ++slot) {
      const int k = graph.neighbour_begin(a) + slot, b = graph.neighbour(a, slot);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) triplets.emplace_back(3 * a + r, 3 * b + c, scale * evaluator.block(k)[3 * r + c]);
    }
  Eigen::SparseMatrix<double> out(3 * structure.num_vertices(), 3 * structure.num_vertices());
  out.setFromTriplets(triplets.begin(), triplets.end());
  return out;
}

}  // namespace

Eigen::SparseMatrix<double> RestHessian(const Topology& topology, const Positions& shape, const Material& material,
                                        int num_threads) {
  material.Validate();
  CheckShape(topology, shape, "the shape");
  const SystemStructure structure(topology, ActiveModelOf(topology, material, {}));
  SystemEvaluator evaluator(&structure, material, num_threads);
  if (!evaluator.EvaluateJacobianAtRest(shape)) throw Error("metric: not finite (degenerate triangle)");
  return BlocksToSparse(structure, evaluator, -1.0);
}

ExtrapolationSystem EvaluateExtrapolationSystem(const Topology& topology, const Positions& previous,
                                                const Positions& current, const Positions& next,
                                                const Material& material, bool jacobian, HessianSource source) {
  material.Validate();
  CheckShape(topology, previous, "s_{k-1}");
  CheckShape(topology, current, "s_k");
  CheckShape(topology, next, "s_{k+1}");
  const SystemStructure structure(topology, ActiveModelOf(topology, material, {}));
  SystemEvaluator evaluator(&structure, material, 1, source);
  evaluator.SetStep(previous, current);
  if (!evaluator.Evaluate(next.data(), jacobian))
    throw Error("extrapolation: F is not finite at s_{k+1} (degenerate triangle)");
  ExtrapolationSystem out;
  out.residual = evaluator.residual();
  if (jacobian) out.jacobian = BlocksToSparse(structure, evaluator, 1.0);
  return out;
}

}  // namespace shellspace
