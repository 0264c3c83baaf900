#include "shellspace/spline.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <string>

#include <Eigen/Eigenvalues>

#include "shellspace/elastic_energy.h"
#include "shellspace/gauge.h"
#include "shellspace/path_energy.h"
#include "calculus/geodesic_options.h"
#include "calculus/interpolation_cache.h"
#include "core/parallel.h"
#include "linalg/block_pcg.h"
#include "linalg/fill_ordering.h"
#include "linalg/serial_threads.h"
#include "model/shape_graph.h"
#include "model/vertex_dofs.h"
#include "solvers/line_search.h"
#include "solvers/newton_system.h"
#include "solvers/path_newton.h"

namespace shellspace {
namespace {

using internal::Clock;
using internal::SecondsSince;

std::string Format(double x, int digits = 3) {
  char buffer[40];
  std::snprintf(buffer, sizeof(buffer), "%.*g", digits, x);
  return buffer;
}

// The options of the spline's geodesics (the initialization and the kinked midpoints).
InterpolationOptions GeodesicOptions(const SplineOptions& options, double relative_tolerance) {
  InterpolationOptions geodesic = internal::GeodesicOptionsOf(options);
  geodesic.relative_tolerance = relative_tolerance;
  return geodesic;
}

// Chord steps of the midpoint solve: at most this many, each required to reduce the
// residual by this factor (else Newton takes over from the best iterate).
constexpr int kMaxChordSteps = 4;
constexpr double kChordContraction = 0.5;

// The spline's shapes and dual shapes as one graph of shapes: the spline's N shapes
// (N = K + 1 open, K periodic) first, then one dual shape per term of F. Three energies
// over it share one layout of unknowns (the dual shapes' blocks, then the free shapes'):
//  - the midpoint energy sum_k E_k over the dual shapes, the spline's shapes constant
//    (its Newton solve gives the s~_k; its Hessian is block diagonal, the H_k);
//  - the same energy with the free shapes free too (its off-diagonal blocks are the
//    mixed derivatives d^2 E_k / ds~ ds_j);
//  - F over both (its gradient has F's partial derivatives).
class SplineModel {
 public:
  SplineModel(const Topology& topology, const Material& material, Path shapes, std::vector<int> constant,
              const SplineOptions& options)
      : topology_(topology), material_(material), options_(options), num_shapes_(static_cast<int>(shapes.size())) {
    const int N = num_shapes_;
    num_steps_ = options.periodic ? N : N - 1;
    const double K = num_steps_;
    weight_ = 4.0 * K * K * K;
    std::vector<bool> is_constant(N, false);
    for (int c : constant) is_constant[c] = true;
    for (int j = 0; j < N; ++j)
      if (!is_constant[j]) free_.push_back(j);
    const int first = options.periodic ? 0 : 1, last = options.periodic ? N - 1 : N - 2;
    for (int k = first; k <= last; ++k) centre_.push_back(k);
    all_ = std::move(shapes);
    const std::vector<bool>& mask = options.fixed.mask;
    std::vector<internal::ShapeSegment> midpoint_segments, f_segments;
    std::vector<int> midpoint_blocks;
    for (int i = 0; i < num_midpoints(); ++i) {
      const int index = N + i;
      Positions midpoint = all_[centre_[i]];
      for (int v = 0; v < static_cast<int>(mask.size()); ++v)
        if (mask[v]) midpoint.row(v) = 0.5 * (all_[previous(i)].row(v) + all_[next(i)].row(v));
      all_.push_back(std::move(midpoint));
      midpoint_blocks.push_back(index);
      midpoint_segments.push_back({previous(i), index, 1.0});
      midpoint_segments.push_back({index, next(i), 1.0});
      f_segments.push_back({centre_[i], index, weight_});
    }
    for (int i = 0; i < num_midpoints(); ++i)
      dofs_.push_back(ChooseVertexDofs(topology, all_[N + i], mask));
    midpoint_graph_ = std::make_unique<internal::ShapeGraph>(static_cast<int>(all_.size()), midpoint_blocks,
                                                            midpoint_segments);
    std::vector<int> blocks = midpoint_blocks;
    for (int j : free_) {
      blocks.push_back(j);
      dofs_.push_back(ChooseVertexDofs(topology, all_[j], mask, false));
    }
    const int threads = options.num_threads;
    if (!free_.empty()) {
      coupled_ = std::make_unique<internal::PathNewtonProblem>(
          topology, material, internal::ShapeGraph(static_cast<int>(all_.size()), blocks, midpoint_segments),
          dofs_, mask, options.hessian, threads, options.reduce_model);
      coupled_->SetDroppedEnergy(all_);
    }
    objective_ = std::make_unique<internal::PathNewtonProblem>(
        topology, material,
        internal::ShapeGraph(static_cast<int>(all_.size()), free_.empty() ? midpoint_blocks : blocks, f_segments),
        free_.empty() ? MidpointDofs() : dofs_, mask, options.hessian, threads, options.reduce_model);
    objective_->SetDroppedEnergy(all_);
    midpoints_ = &cache_.Problem(topology, material, *midpoint_graph_, MidpointDofs(), mask, options.hessian, threads,
                                 options.reduce_model);
    midpoints_->SetDroppedEnergy(all_);
    adjoint_ = std::make_unique<internal::NewtonSystem>(*midpoints_, NewtonLinearSolver::kBlockPcg,
                                                        internal::CholeskyOrderingOf(options.ordering));
    num_midpoint_unknowns_ = midpoints_->num_unknowns();
  }

  int num_midpoints() const { return static_cast<int>(centre_.size()); }
  int num_unknowns() const { return objective_->num_unknowns() - num_midpoint_unknowns_; }
  const std::vector<int>& free_shapes() const { return free_; }
  const std::vector<int>& centres() const { return centre_; }
  int previous(int i) const { return (centre_[i] - 1 + num_shapes_) % num_shapes_; }
  int next(int i) const { return (centre_[i] + 1) % num_shapes_; }
  double weight() const { return weight_; }
  const Path& shapes() const { return all_; }
  // The free shapes' DOFs (one layout for all), as the problems number them.
  const VertexDofs& free_dofs() const { return objective_->dofs().back(); }

  // Solves for the dual shapes (warm: from their current positions) to an EL residual
  // of `tolerance`; false if that fails. First chord steps on the factors of the last
  // Gradient's midpoint Hessian (one gradient evaluation and back-substitution each),
  // while they contract the residual; then Newton.
  bool SolveMidpoints(double tolerance, int* iterations) {
    if (have_factors_) {
      Path best = all_;
      double best_el = std::numeric_limits<double>::infinity();
      for (int chord = 0; chord <= kMaxChordSteps; ++chord) {
        Eigen::VectorXd gradient;
        double el = 0.0;
        const double energy = midpoints_->Evaluate(all_, &gradient, &el, nullptr);
        if (!std::isfinite(energy) || !(el < kChordContraction * best_el)) break;
        best_el = el;
        if (el <= tolerance) return true;
        best = all_;
        if (chord == kMaxChordSteps) break;
        midpoints_->Step(-SolveMidpointHessian(gradient), 1.0, &all_);
        ++*iterations;
      }
      all_ = std::move(best);
    }
    internal::NewtonOptions newton;
    newton.tolerance = tolerance;
    newton.linear_solver = NewtonLinearSolver::kBlockPcg;
    newton.ordering = internal::CholeskyOrderingOf(options_.ordering);
    newton.max_iterations = 100;
    newton.num_threads = options_.num_threads;
    const internal::NewtonReport r =
        internal::MinimizePathEnergyNewton(*midpoints_, &all_, newton, cache_.solver_state());
    *iterations += r.iterations;
    return r.converged;
  }

  // The dual shapes whose centre is a constant shape (a key frame, where the piecewise
  // geodesic kinks) as 2-step geodesics of their neighbours, each on its own (the
  // others start at their centres, the midpoints of the geodesics through them).
  void InitializeKinkedMidpoints(const std::vector<bool>& constant, double relative_tolerance, int* iterations) {
    InterpolationOptions geodesic = GeodesicOptions(options_, relative_tolerance);
    internal::PathNewtonCache cache;
    for (int i = 0; i < num_midpoints(); ++i) {
      if (!constant[centre_[i]]) continue;
      geodesic.initial_guess = {all_[previous(i)], all_[num_shapes_ + i], all_[next(i)]};
      InterpolationReport report;
      const Path triple =
          internal::Interpolate(topology_, all_[previous(i)], all_[next(i)], 2, material_, geodesic, &report, &cache);
      *iterations += report.iterations + report.coarse_iterations;
      all_[num_shapes_ + i] = triple[1];
    }
  }

  // Moves the free shapes by alpha * step (reduced unknowns of the free shapes).
  void Step(const Eigen::VectorXd& step, double alpha) {
    Eigen::VectorXd full = Eigen::VectorXd::Zero(objective_->num_unknowns());
    full.tail(step.size()) = step;
    objective_->Step(full, alpha, &all_);
  }

  void SetShapes(const Path& shapes) { all_ = shapes; }

  double Energy() const { return objective_->Energy(all_); }

  // F and its reduced gradient over the free shapes (by the adjoint of the midpoints'
  // optimality conditions, see spline.h); its max-norm in *residual.
  double Gradient(Eigen::VectorXd* gradient, double* residual) {
    Eigen::VectorXd partial, midpoint_gradient;
    double el = 0.0;
    const double energy =
        objective_->Evaluate(all_, &partial, &el, coupled_ ? &objective_hessian_ : nullptr, nullptr, true);
    if (!std::isfinite(energy)) return energy;
    // The midpoints' Hessian is the coupled one's leading block (the same pattern).
    if (coupled_) {
      Eigen::VectorXd unused;
      coupled_->Evaluate(all_, &unused, &el, &coupled_hessian_);
      midpoint_hessian_ = coupled_hessian_.topLeftCorner(num_midpoint_unknowns_, num_midpoint_unknowns_);
    }
    if (!coupled_ || midpoint_hessian_.nonZeros() != midpoints_->pattern().nonZeros())
      midpoints_->Evaluate(all_, &midpoint_gradient, &el, &midpoint_hessian_);
    adjoint_->Reset();
    adjoint_->Factorize(midpoint_hessian_, true, &midpoint_shift_);
    have_factors_ = true;
    const Eigen::VectorXd lambda = SolveMidpointHessian(partial.head(num_midpoint_unknowns_));
    const int n = num_unknowns();
    *gradient = partial.tail(n);
    if (coupled_) {
      Eigen::VectorXd x = Eigen::VectorXd::Zero(coupled_->num_unknowns());
      x.head(num_midpoint_unknowns_) = lambda;
      const Eigen::VectorXd y = coupled_hessian_.selfadjointView<Eigen::Upper>() * x;
      *gradient -= y.tail(n);
    }
    *residual = n > 0 ? gradient->cwiseAbs().maxCoeff() : 0.0;
    return energy;
  }

  // Moves the free shapes by alpha * step and the dual shapes by their linear
  // prediction alpha * ds~/ds step (from the last Gradient's Hessians): a warm start
  // that is right to first order, so that a loosely solved F is right to first order
  // along the step too.
  void PredictedStep(const Eigen::VectorXd& step, double alpha) {
    if (coupled_) {
      Eigen::VectorXd x = Eigen::VectorXd::Zero(coupled_->num_unknowns());
      x.tail(step.size()) = alpha * step;
      const Eigen::VectorXd y = coupled_hessian_.selfadjointView<Eigen::Upper>() * x;
      Eigen::VectorXd full = Eigen::VectorXd::Zero(coupled_->num_unknowns());
      full.head(num_midpoint_unknowns_) = -SolveMidpointHessian(y.head(num_midpoint_unknowns_));
      full.tail(step.size()) = alpha * step;
      coupled_->Step(full, 1.0, &all_);
    } else {
      Step(step, alpha);
    }
  }

  // The product of the reduced Gauss-Newton matrix P^T A P with v (the free shapes'
  // unknowns), A the Gauss-Newton matrix of F's terms in (s~, s) and P = [ds~/ds; I],
  // ds~/ds = -H~^{-1} C with C the midpoints' mixed Hessian, all from the last Gradient:
  //     P^T A P v = u_s - C^T H~^{-1} u_s~,  u = A [-H~^{-1} C v; v].
  // Two solves with H~'s factors and three sparse products.
  Eigen::VectorXd ReducedGaussNewtonProduct(const Eigen::VectorXd& v) const {
    const int m = num_midpoint_unknowns_, n = num_unknowns();
    Eigen::VectorXd x = Eigen::VectorXd::Zero(m + n);
    x.tail(n) = v;
    const Eigen::VectorXd cv = coupled_hessian_.selfadjointView<Eigen::Upper>() * x;
    x.head(m) = -SolveMidpointHessian(cv.head(m));
    const Eigen::VectorXd u = objective_hessian_.selfadjointView<Eigen::Upper>() * x;
    Eigen::VectorXd z = Eigen::VectorXd::Zero(m + n);
    z.head(m) = SolveMidpointHessian(u.head(m));
    const Eigen::VectorXd ctz = coupled_hessian_.selfadjointView<Eigen::Upper>() * z;
    return u.tail(n) - ctz.tail(n);
  }

  // 4 K^4 W[s_k, s~_k] per term.
  std::vector<double> Accelerations() const {
    std::vector<double> a;
    const double K = num_steps_;
    for (int i = 0; i < num_midpoints(); ++i)
      a.push_back(4.0 * K * K * K * K *
                  ElasticEnergy(topology_, all_[centre_[i]], all_[num_shapes_ + i], material_).total);
    return a;
  }

 private:
  // H~^{-1} b with the factors of the last Gradient's midpoint Hessian.
  Eigen::VectorXd SolveMidpointHessian(const Eigen::VectorXd& b) const {
    // The Hessian is block diagonal: its blocks' factors solve it, unless a block was
    // shifted to be factorized (then CG on the Hessian itself, preconditioned by them).
    if (midpoint_shift_ == 0.0) return adjoint_->SolveWithBlockFactors(b);
    internal::CgResult cg;
    return -adjoint_->Solve(midpoint_hessian_, b, 1e-14, 10, &cg);
  }

  std::vector<VertexDofs> MidpointDofs() const {
    return std::vector<VertexDofs>(dofs_.begin(), dofs_.begin() + num_midpoints());
  }

  const Topology& topology_;
  Material material_;
  SplineOptions options_;
  int num_shapes_;
  int num_steps_ = 0;
  double weight_ = 0.0;
  std::vector<int> free_, centre_;
  Path all_;
  std::vector<VertexDofs> dofs_;  // the dual shapes' (gauge removed), then the free shapes'
  std::unique_ptr<internal::ShapeGraph> midpoint_graph_;
  internal::PathNewtonCache cache_;
  internal::PathNewtonProblem* midpoints_ = nullptr;
  std::unique_ptr<internal::PathNewtonProblem> coupled_, objective_;
  std::unique_ptr<internal::NewtonSystem> adjoint_;
  Eigen::SparseMatrix<double> midpoint_hessian_, coupled_hessian_, objective_hessian_;
  bool have_factors_ = false;  // adjoint_ holds the factors of midpoint_hessian_
  double midpoint_shift_ = 0.0;  // the shift of those factors
  int num_midpoint_unknowns_ = 0;
};

// The preconditioner of the Gauss-Newton system's CG: (K^3 (D^T D) (x) G)^{-1}
// (spline.h), D the second differences of the free shapes' unknowns (all of one
// layout), G the Hessian of W[r, .] at r for the reference shape r, in its
// gauge-removed unknowns.
class KroneckerPreconditioner {
 public:
  KroneckerPreconditioner(const Topology& topology, const Material& material, const SplineOptions& options,
                          const SplineModel& model, const Positions& reference)
      : free_dofs_(model.free_dofs()), num_vertices_(topology.num_vertices) {
    const std::vector<int>& free = model.free_shapes();
    const int n = static_cast<int>(free.size());
    std::vector<int> column(model.shapes().size(), -1);
    for (int j = 0; j < n; ++j) column[free[j]] = j;
    Eigen::MatrixXd d = Eigen::MatrixXd::Zero(model.num_midpoints(), n);
    for (int i = 0; i < model.num_midpoints(); ++i) {
      const int shapes[3] = {model.previous(i), model.centres()[i], model.next(i)};
      const double coefficients[3] = {1.0, -2.0, 1.0};
      for (int t = 0; t < 3; ++t)
        if (column[shapes[t]] >= 0) d(i, column[shapes[t]]) += coefficients[t];
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(model.weight() / 4.0 * d.transpose() * d);
    basis_ = eigen.eigenvectors();
    values_ = eigen.eigenvalues();
    path_ = {reference, reference};
    problem_ = std::make_unique<internal::PathNewtonProblem>(
        topology, material, internal::ShapeGraph(2, {1}, {{0, 1, 1.0}}),
        std::vector<VertexDofs>{ChooseVertexDofs(topology, reference, options.fixed.mask)}, options.fixed.mask,
        options.hessian, options.num_threads, options.reduce_model);
    Eigen::VectorXd gradient;
    double el = 0.0, shift = 0.0;
    problem_->Evaluate(path_, &gradient, &el, &hessian_);
    system_ = std::make_unique<internal::NewtonSystem>(*problem_, NewtonLinearSolver::kCholesky,
                                                       internal::CholeskyOrderingOf(options.ordering));
    system_->Factorize(hessian_, true, &shift);
  }

  // The modes (r's shapes in the eigenbasis of D^T D) are solved with G together, in
  // one pass over its factor.
  Eigen::VectorXd Apply(const Eigen::VectorXd& r) const {
    const int n = static_cast<int>(values_.size());
    const int size = free_dofs_.num_dofs;
    const VertexDofs& g_dofs = problem_->dofs().front();
    const Eigen::MatrixXd modes = Eigen::Map<const Eigen::MatrixXd>(r.data(), size, n) * basis_;
    Positions full(num_vertices_, 3);
    Eigen::MatrixXd reduced(problem_->num_unknowns(), n);
    for (int i = 0; i < n; ++i) {
      full.setZero();
      internal::Prolong(free_dofs_, modes.col(i).data(), 1.0, &full);
      internal::Restrict(g_dofs, full.data(), reduced.col(i).data());
    }
    reduced = system_->SolveColumns(std::move(reduced));
    Eigen::MatrixXd solved(size, n);
    for (int i = 0; i < n; ++i) {
      full.setZero();
      internal::Prolong(g_dofs, reduced.col(i).data(), 1.0 / values_(i), &full);
      internal::Restrict(free_dofs_, full.data(), solved.col(i).data());
    }
    Eigen::VectorXd out(r.size());
    Eigen::Map<Eigen::MatrixXd>(out.data(), size, n) = solved * basis_.transpose();
    return out;
  }

 private:
  VertexDofs free_dofs_;
  int num_vertices_;
  Eigen::MatrixXd basis_;
  Eigen::VectorXd values_;
  Path path_;
  std::unique_ptr<internal::PathNewtonProblem> problem_;
  Eigen::SparseMatrix<double> hessian_;
  std::unique_ptr<internal::NewtonSystem> system_;
};

void CheckInput(const Topology& topology, const SplineKeyFrames& key_frames, int K, const SplineOptions& options) {
  const std::string w = "spline";
  const int n = static_cast<int>(key_frames.shapes.size());
  if (options.periodic ? n < 2 : n < 3)
    throw Error(w + ": " + (options.periodic ? "a periodic spline needs at least 2 key frames, got "
                                             : "an open spline needs at least 3 key frames, got ") +
                std::to_string(n));
  if (static_cast<int>(key_frames.indices.size()) != n)
    throw Error(w + ": " + std::to_string(key_frames.indices.size()) + " key-frame indices for " + std::to_string(n) +
                " key frames");
  for (int i = 0; i < n; ++i) {
    if (key_frames.shapes[i].rows() != topology.num_vertices)
      throw Error(w + ": key frame " + std::to_string(i) + " has " + std::to_string(key_frames.shapes[i].rows()) +
                  " vertices, the topology " + std::to_string(topology.num_vertices));
    if (!key_frames.shapes[i].allFinite())
      throw Error(w + ": key frame " + std::to_string(i) + " has non-finite coordinates");
    if (i > 0 && key_frames.indices[i] <= key_frames.indices[i - 1])
      throw Error(w + ": key-frame times must increase, got " + std::to_string(key_frames.indices[i - 1]) +
                  " then " + std::to_string(key_frames.indices[i]));
  }
  if (options.periodic) {
    if (key_frames.indices.front() < 0 || key_frames.indices.back() >= K)
      throw Error(w + ": the key-frame times of a periodic spline of " + std::to_string(K) +
                  " steps must lie in [0, " + std::to_string(K) + ")");
  } else if (key_frames.indices.front() != 0 || key_frames.indices.back() != K) {
    throw Error(w + ": the key-frame times of an open spline of " + std::to_string(K) +
                " steps must start at 0 and end at " + std::to_string(K));
  }
  options.fixed.ValidateLinear(topology.num_vertices, w);
  if (!(options.relative_tolerance >= 0) || !(options.absolute_tolerance >= 0))
    throw Error(w + ": tolerances must be >= 0");
  if (options.max_iterations < 0) throw Error(w + ": max_iterations must be >= 0");
}

// The loosest midpoint tolerance relative to the reduced gradient's max-norm r over the
// spline weight: the error of F's gradient is about this fraction of r. Near the end it
// shrinks with r^2 (see MidpointTolerance), so that F resolves the line search's
// decreases.
constexpr double kMidpointForcing = 1e-2;
// The Gauss-Newton direction's CG: its largest forcing and iteration limit; the line
// search's shortest step.
constexpr double kMaxForcing = 0.1;
constexpr int kMaxCgIterations = 100;
constexpr double kMinStep = 1.0 / (1 << 20);

double MidpointTolerance(double residual, double initial_residual, double absolute, double weight) {
  const double r = std::max(residual, absolute);
  const double ratio = initial_residual > 0 ? std::min(1.0, r / initial_residual) : 1.0;
  return kMidpointForcing * r * ratio / weight;
}

void Say(const SplineOptions& options, const std::string& line) {
  if (options.progress) options.progress(line);
}

// The spline's path (the N = K + 1 or K shapes) with K - periodic wrap: the piecewise
// geodesic through the key frames.
Path PiecewiseGeodesic(const Topology& topology, const SplineKeyFrames& key_frames, int K, const Material& material,
                       const SplineOptions& options, int* iterations) {
  const int n = static_cast<int>(key_frames.shapes.size());
  const int N = options.periodic ? K : K + 1;
  Path path(N);
  const InterpolationOptions geodesic = GeodesicOptions(options, options.geodesic_relative_tolerance);
  const int segments = options.periodic ? n : n - 1;
  internal::PathNewtonCache cache;
  for (int s = 0; s < segments; ++s) {
    const int begin = key_frames.indices[s];
    const int end = s + 1 < n ? key_frames.indices[s + 1] : key_frames.indices[0] + K;
    const Positions& a = key_frames.shapes[s];
    const Positions& b = key_frames.shapes[(s + 1) % n];
    Say(options, "spline: geodesic " + std::to_string(s + 1) + " of " + std::to_string(segments) + " (" +
                     std::to_string(end - begin) + " steps)");
    InterpolationReport report;
    const Path segment = internal::Interpolate(topology, a, b, end - begin, material, geodesic, &report, &cache);
    *iterations += report.iterations + report.coarse_iterations;
    for (int k = 1; k < end - begin; ++k) path[(begin + k) % N] = segment[k];
  }
  for (int i = 0; i < n; ++i) path[key_frames.indices[i]] = key_frames.shapes[i];
  return path;
}

std::vector<double> Dissipation(const Topology& topology, const Path& path, const Material& material, bool periodic,
                                int num_threads) {
  Path steps = path;
  if (periodic) steps.push_back(path.front());
  const int K = static_cast<int>(steps.size()) - 1;
  const PathEnergySummary summary = EvaluatePathEnergy(topology, steps, material, num_threads);
  std::vector<double> d;
  for (const EnergySplit& w : summary.steps) d.push_back(double(K) * K * w.total);
  return d;
}

// Per shape of the spline: the terms' accelerations at their centres, 0 elsewhere.
std::vector<double> PerShape(const SplineModel& model, int num_shapes) {
  std::vector<double> per_shape(num_shapes, 0.0);
  const std::vector<double> a = model.Accelerations();
  for (int i = 0; i < model.num_midpoints(); ++i) per_shape[model.centres()[i]] = a[i];
  return per_shape;
}

}  // namespace

SplineKeyFrames EvenlySpacedKeyFrames(std::vector<Positions> shapes, int steps_per_segment) {
  if (steps_per_segment < 1)
    throw Error("spline: the steps per segment must be >= 1, got " + std::to_string(steps_per_segment));
  SplineKeyFrames key_frames;
  for (int i = 0; i < static_cast<int>(shapes.size()); ++i) key_frames.indices.push_back(i * steps_per_segment);
  key_frames.shapes = std::move(shapes);
  return key_frames;
}

double SplineEnergy(const Topology& topology, const Path& path, const std::vector<int>& constant,
                    const Material& material, const SplineOptions& options, double midpoint_tolerance,
                    std::vector<Positions>* gradient, std::vector<double>* acceleration) {
  material.Validate();
  const int N = static_cast<int>(path.size());
  if (N < (options.periodic ? 2 : 3)) throw Error("spline energy: too few shapes, " + std::to_string(N));
  for (const Positions& shape : path)
    if (shape.rows() != topology.num_vertices || !shape.allFinite())
      throw Error("spline energy: every shape needs " + std::to_string(topology.num_vertices) + " finite vertices");
  for (int c : constant)
    if (c < 0 || c >= N) throw Error("spline energy: constant shape " + std::to_string(c) + " out of range");
  options.fixed.Validate(topology.num_vertices, "spline energy");
  SplineModel model(topology, material, path, constant, options);
  int iterations = 0;
  model.SolveMidpoints(midpoint_tolerance, &iterations);
  double energy = model.Energy();
  if (gradient) {
    Eigen::VectorXd g;
    double residual = 0.0;
    energy = model.Gradient(&g, &residual);
    gradient->assign(N, Positions::Zero(topology.num_vertices, 3));
    const int size = model.free_dofs().num_dofs;
    for (int j = 0; j < static_cast<int>(model.free_shapes().size()); ++j)
      internal::Prolong(model.free_dofs(), g.data() + j * size, 1.0, &(*gradient)[model.free_shapes()[j]]);
  }
  if (acceleration) *acceleration = PerShape(model, N);
  return energy;
}

Path Spline(const Topology& topology, const SplineKeyFrames& key_frames, int num_steps, const Material& material,
            const SplineOptions& options, SplineReport* report_out) {
  const Clock::time_point start = Clock::now();
  material.Validate();
  const int K = num_steps;
  if (K < 1) throw Error("spline: the number of steps K must be >= 1, got " + std::to_string(K));
  CheckInput(topology, key_frames, K, options);
  // The CG products and the preconditioner run many single-vector triangular solves,
  // several at once on the solver's threads: OpenBLAS's own threads only contend.
  internal::SerialBlas serial_blas(options.num_threads);
  SplineReport report;
  Path path = PiecewiseGeodesic(topology, key_frames, K, material, options, &report.geodesic_iterations);
  report.seconds_initialization = SecondsSince(start);
  const int N = static_cast<int>(path.size());

  SplineModel model(topology, material, path, key_frames.indices, options);
  const double weight = model.weight();
  const int n = model.num_unknowns();
  report.evaluations = 1;
  {
    std::vector<bool> constant(N, false);
    for (int i : key_frames.indices) constant[i] = true;
    model.InitializeKinkedMidpoints(constant, options.geodesic_relative_tolerance, &report.midpoint_iterations);
  }
  Eigen::VectorXd gradient;
  double residual = 0.0;
  double energy = model.Gradient(&gradient, &residual);
  report.piecewise_spline_energy = energy;
  report.initial_residual = residual;
  const double tolerance = std::max(options.relative_tolerance * residual, options.absolute_tolerance);
  report.tolerance = tolerance;
  report.termination = Termination::kMaxIterations;
  if (!std::isfinite(energy)) {
    report.termination = Termination::kDegenerate;
    report.message = "the piecewise geodesic has a degenerate dual shape (infinite energy)";
  }

  std::unique_ptr<KroneckerPreconditioner> preconditioner;
  if (n > 0 && std::isfinite(energy)) {
    const std::vector<int>& free = model.free_shapes();
    preconditioner = std::make_unique<KroneckerPreconditioner>(topology, material, options, model,
                                                               path[free[free.size() / 2]]);
  }
  for (int iteration = 0; std::isfinite(energy); ++iteration) {
    if (residual <= tolerance || n == 0) {
      report.converged = true;
      report.termination = Termination::kConverged;
      report.message = "converged: reduced gradient " + Format(residual) + " <= " + Format(tolerance);
      break;
    }
    if (iteration >= options.max_iterations) {
      report.message = "not converged: " + std::to_string(iteration) + " iterations, reduced gradient " +
                       Format(residual) + " > " + Format(tolerance);
      break;
    }
    // The Gauss-Newton direction: CG on the reduced Gauss-Newton matrix, preconditioned
    // by the Kronecker model, to a relative residual that shrinks with the gradient.
    Clock::time_point phase = Clock::now();
    const double forcing = std::min(kMaxForcing, std::sqrt(residual / report.initial_residual));
    internal::CgResult cg;
    Eigen::VectorXd direction = internal::PreconditionedCg(
        -gradient, forcing, kMaxCgIterations,
        [&](const Eigen::VectorXd& v) { return model.ReducedGaussNewtonProduct(v); },
        [&](const Eigen::VectorXd& r) { return preconditioner->Apply(r); }, &cg);
    report.cg_iterations += cg.iterations;
    double slope = gradient.dot(direction);
    if (!(slope < 0)) {
      direction = -preconditioner->Apply(gradient);
      slope = gradient.dot(direction);
    }
    report.seconds_direction += SecondsSince(phase);
    phase = Clock::now();
    const double midpoint_tolerance =
        MidpointTolerance(residual, report.initial_residual, options.absolute_tolerance, weight);
    const Path current = model.shapes();
    const double slack = internal::RoundingSlack(energy);
    const double step = internal::Backtrack(kMinStep, [&](double alpha) {
      model.SetShapes(current);
      model.PredictedStep(direction, alpha);
      ++report.evaluations;
      if (!model.SolveMidpoints(midpoint_tolerance, &report.midpoint_iterations)) return false;
      return internal::SufficientDecrease(model.Energy(), energy, slope, alpha, slack);
    });
    report.seconds_line_search += SecondsSince(phase);
    if (step == 0.0) {
      model.SetShapes(current);
      report.converged = residual <= 10 * tolerance;
      report.termination = Termination::kLineSearchFailed;
      report.message = std::string(report.converged ? "converged" : "not converged") +
                       ": no decrease of F along the Gauss-Newton direction, reduced gradient " + Format(residual) +
                       " (tolerance " + Format(tolerance) + ")";
      break;
    }
    phase = Clock::now();
    energy = model.Gradient(&gradient, &residual);
    report.seconds_gradient += SecondsSince(phase);
    report.iterations = iteration + 1;
    Say(options, "spline: iteration " + std::to_string(iteration + 1) + ", F " + Format(energy, 10) +
                     ", reduced gradient " + Format(residual) + ", step " + Format(step) + ", " +
                     std::to_string(cg.iterations) + " CG iterations");
  }
  path.assign(model.shapes().begin(), model.shapes().begin() + N);
  for (int i = 0; i < static_cast<int>(key_frames.shapes.size()); ++i) path[key_frames.indices[i]] = key_frames.shapes[i];
  if (report_out) {
    report.spline_energy = energy;
    report.residual = residual;
    report.dissipation = Dissipation(topology, path, material, options.periodic, options.num_threads);
    report.acceleration = PerShape(model, N);
    report.seconds = SecondsSince(start);
    *report_out = std::move(report);
  }
  return path;
}

}  // namespace shellspace
