#include "solvers/path_newton.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>

#include <Eigen/SparseCore>

#include "shellspace/elastic_energy.h"
#include "core/parallel.h"
#include "derivatives/element_evaluation.h"
#include "linalg/serial_threads.h"
#include "model/vertex_dofs.h"
#include "solvers/line_search.h"
#include "solvers/newton_system.h"
#include "solvers/rounding_floor.h"

namespace shellspace {
namespace internal {

PathNewtonProblem::PathNewtonProblem(const Topology& topology, const Material& material, ShapeGraph shapes,
                                     std::vector<VertexDofs> dofs, std::vector<bool> fixed, HessianSource source,
                                     int num_threads, bool reduce_model)
    : topology_(topology),
      material_(material),
      shapes_(std::move(shapes)),
      dofs_(std::move(dofs)),
      fixed_(std::move(fixed)),
      source_(source),
      num_threads_(std::max(1, num_threads)),
      reduce_model_(reduce_model),
      model_(FindActiveModel(topology, fixed_, true, material.bending_weight > 0.0, reduce_model)),
      graph_(topology, model_, VertexOrder::kBreadthFirst),
      assembly_(MakeAssembly()),
      partition_(PartitionElements(graph_, num_threads_, ElementListOrder::kByFirstVertex)) {}

PathHessianAssembly PathNewtonProblem::MakeAssembly() {
  const int num_blocks = shapes_.num_blocks();
  if (num_blocks < 1 || static_cast<int>(dofs_.size()) != num_blocks)
    throw Error("path Newton: need at least one free shape and DOFs for each");
  block_offset_.assign(num_blocks, 0);
  for (int b = 0; b < num_blocks; ++b) {
    block_offset_[b] = num_unknowns_;
    num_unknowns_ += dofs_[b].num_dofs;
  }
  for (VertexDofs& d : dofs_) {
    int offset = 0;
    for (int v : graph_.order()) d.offset[v] = offset, offset += d.dims[v];
  }
  return PathHessianAssembly(graph_, shapes_, dofs_, block_offset_, num_unknowns_);
}

bool PathNewtonProblem::Matches(const Topology& topology, const Material& material, const ShapeGraph& shapes,
                                const std::vector<VertexDofs>& dofs, const std::vector<bool>& fixed,
                                HessianSource source, int num_threads, bool reduce_model) const {
  if (&topology != &topology_ || material.mu != material_.mu || material.lambda != material_.lambda ||
      material.bending_weight != material_.bending_weight || shapes != shapes_ || fixed != fixed_ ||
      source != source_ || std::max(1, num_threads) != num_threads_ || reduce_model != reduce_model_ ||
      dofs.size() != dofs_.size())
    return false;
  for (std::size_t k = 0; k < dofs.size(); ++k)
    if (dofs[k].dims != dofs_[k].dims) return false;
  return true;
}

void PathNewtonProblem::Rebind(const std::vector<VertexDofs>& dofs) {
  // The offsets stay: they follow this problem's breadth-first order (MakeAssembly).
  for (std::size_t k = 0; k < dofs.size(); ++k) {
    dofs_[k].basis = dofs[k].basis;
    dofs_[k].gauge_vertices = dofs[k].gauge_vertices;
  }
}

void PathNewtonProblem::SetSegmentGroups(const std::vector<int>& segment_group,
                                         const ProcessGroup& processes) {
  std::vector<int> offsets;
  for (int b = 0; b <= num_blocks(); ++b) offsets.push_back(block_offset(b));
  groups_ = std::make_shared<const SegmentGroups>(shapes_, segment_group, offsets, assembly_.pattern(),
                                                  topology_.num_vertices, processes);
}

void PathNewtonProblem::SetDroppedEnergy(const Path& path) {
  dropped_energy_ = DroppedEnergy(topology_, path, shapes_, material_, model_);
}

ModelSize PathNewtonProblem::modelled() const {
  return GraphModelSize(model_, static_cast<int>(shapes_.segments().size()), dofs_);
}

ModelSize PathNewtonProblem::full() const {
  return FullGraphModelSize(topology_, shapes_.num_blocks(), static_cast<int>(shapes_.segments().size()), true,
                            material_.bending_weight > 0.0);
}

double PathNewtonProblem::Energy(const Path& path) const {
  // Factored by the first weight, so that a path's equal weights K multiply its sum once.
  const std::vector<ShapeSegment>& segments = shapes_.segments();
  const double unit = segments.front().weight;
  // The sum over segments [begin, end), +infinity where a triangle degenerates.
  auto sum = [&](int begin, int end) {
    double energy = 0.0;
    Element<3> face;
    Element<4> hinge;
    for (int k = begin; k < end; ++k) {
      const ShapeSegment& segment = segments[k];
      const double* x = path[segment.undeformed].data();
      const double* y = path[segment.deformed].data();
      const double r = segment.weight / unit;
      for (const std::array<int, 3>& v : graph_.triangles()) {
        const double* xs[3] = {x + 3 * v[0], x + 3 * v[1], x + 3 * v[2]};
        const double* ys[3] = {y + 3 * v[0], y + 3 * v[1], y + 3 * v[2]};
        if (!EvaluateMembraneElement(source_, material_, xs, ys, ElementOrder::kValue, &face))
          return std::numeric_limits<double>::infinity();
        energy += r * face.energy;
      }
      for (const std::array<int, 4>& v : graph_.hinges()) {
        const double* xs[4] = {x + 3 * v[0], x + 3 * v[1], x + 3 * v[2], x + 3 * v[3]};
        const double* ys[4] = {y + 3 * v[0], y + 3 * v[1], y + 3 * v[2], y + 3 * v[3]};
        if (!EvaluateHingeElement(source_, xs, ys, ElementOrder::kValue, &hinge))
          return std::numeric_limits<double>::infinity();
        energy += r * (material_.bending_weight * hinge.energy);
      }
    }
    return energy;
  };
  double energy = 0.0;
  if (!groups_) {
    energy = sum(0, static_cast<int>(segments.size()));
  } else {
    std::vector<double> mine;
    for (int g = 0; g < groups_->num_groups(); ++g)
      if (groups_->Evaluates(g)) mine.push_back(sum(groups_->segment_begin(g), groups_->segment_begin(g + 1)));
    energy = groups_->SumEnergies(mine);
  }
  energy = unit * energy + dropped_energy_;
  return std::isfinite(energy) ? energy : std::numeric_limits<double>::infinity();
}

double PathNewtonProblem::Evaluate(const Path& path, Eigen::VectorXd* gradient, double* el_residual,
                                   Eigen::SparseMatrix<double>* hessian, double* gradient_scale,
                                   bool gauss_newton) const {
  const int m = topology_.num_vertices;
  const int num_blocks = shapes_.num_blocks();
  const std::vector<ShapeSegment>& segments = shapes_.segments();
  const bool want_hessian = hessian != nullptr;
  const ElementOrder order = want_hessian ? ElementOrder::kHessian : ElementOrder::kGradient;
  const SparsePattern& pattern = assembly_.pattern();
  if (want_hessian && hessian->nonZeros() != pattern.nonZeros()) pattern.Apply(hessian);  // values zeroed below
  const Eigen::Index nnz = pattern.nonZeros();
  const int threads = partition_.num_threads();
  double* values = want_hessian ? hessian->valuePtr() : nullptr;
  full_gradient_.setZero(3 * static_cast<Eigen::Index>(m) * num_blocks);
  gradient_magnitude_.setZero(full_gradient_.size());
  if (want_hessian) {
    RunOnThreads(threads, [&](int t) {
      std::fill(values + nnz * t / threads, values + nnz * (t + 1) / threads, 0.0);
    });
  }
  std::vector<double> energies(threads, 0.0);
  std::vector<int> finite(threads, 1);
  int begin = 0, end = static_cast<int>(segments.size());  // the segments evaluated
  // Owner computes: thread t evaluates the elements touching its vertices and writes
  // only their gradient entries and the Hessian columns of their nodes (race-free,
  // straight into the output); elements on a partition boundary are evaluated twice.
  auto work = [&](int t) {
    const std::vector<int>& owner = partition_.owner;
    const PathScatterTarget target{t, &owner, full_gradient_.data(), gradient_magnitude_.data(), values};
    Element<3> face;
    Element<4> hinge;
    for (int k = begin; k < end; ++k) {
      const ShapeSegment& segment = segments[k];
      const double* x = path[segment.undeformed].data();
      const double* y = path[segment.deformed].data();
      const double K = segment.weight;
      // A segment with a constant shape varies on its other side only.
      const ElementVariables variables = shapes_.block(segment.undeformed) < 0 ? ElementVariables::kDeformed
                                         : shapes_.block(segment.deformed) < 0 ? ElementVariables::kUndeformed
                                                                               : ElementVariables::kBoth;
      for (int i : partition_.triangles[t]) {
        const std::array<int, 3>& v = graph_.triangles()[i];
        const double* xs[3] = {x + 3 * v[0], x + 3 * v[1], x + 3 * v[2]};
        const double* ys[3] = {y + 3 * v[0], y + 3 * v[1], y + 3 * v[2]};
        const bool ok = gauss_newton ? GaussNewtonMembraneElement(material_, xs, ys, &face)
                                     : EvaluateMembraneElement(source_, material_, xs, ys, order, &face, variables);
        if (!ok) finite[t] = 0;
        if (owner[v[0]] == t) energies[t] += K * face.energy;
        face.gradient *= K;
        if (want_hessian) face.hessian *= K;
        assembly_.Scatter<3>(dofs_, target, k, v, graph_.triangle_slots(i), face.gradient.data(), face.hessian.data(),
                             18);
      }
      if (material_.bending_weight <= 0.0) continue;
      const double w = K * material_.bending_weight;
      for (int i : partition_.hinges[t]) {
        const std::array<int, 4>& v = graph_.hinges()[i];
        const double* xs[4] = {x + 3 * v[0], x + 3 * v[1], x + 3 * v[2], x + 3 * v[3]};
        const double* ys[4] = {y + 3 * v[0], y + 3 * v[1], y + 3 * v[2], y + 3 * v[3]};
        const bool ok = gauss_newton ? GaussNewtonHingeElement(xs, ys, &hinge)
                                     : EvaluateHingeElement(source_, xs, ys, order, &hinge, variables);
        if (!ok) finite[t] = 0;
        if (owner[v[0]] == t) energies[t] += w * hinge.energy;
        hinge.gradient *= w;
        if (want_hessian) hinge.hessian *= w;
        assembly_.Scatter<4>(dofs_, target, k, v, graph_.hinge_slots(i), hinge.gradient.data(), hinge.hessian.data(),
                             24);
      }
    }
  };
  // The energy of segments [begin, end) and whether it is finite.
  auto evaluate = [&](int first, int last, bool* all_finite) {
    begin = first, end = last;
    std::fill(energies.begin(), energies.end(), 0.0);
    std::fill(finite.begin(), finite.end(), 1);
    RunOnThreads(threads, work);
    double energy = 0.0;
    *all_finite = true;
    for (int t = 0; t < threads; ++t) energy += energies[t], *all_finite = *all_finite && finite[t];
    return energy;
  };
  double total_energy = 0.0;
  bool all_finite = true;
  if (!groups_) {
    total_energy = evaluate(begin, end, &all_finite);
  } else {
    const SegmentGroups::Output out{full_gradient_.data(), gradient_magnitude_.data(), values};
    std::vector<double> buffer;
    for (int g = 0; g < groups_->num_groups(); ++g) {
      if (!groups_->Evaluates(g)) continue;
      bool group_finite = true;
      const double energy = evaluate(groups_->segment_begin(g), groups_->segment_begin(g + 1), &group_finite);
      groups_->Pack(g, energy, group_finite, out, &buffer);
    }
    total_energy = groups_->Unpack(buffer, out, &all_finite);
  }
  // Reduce the gradient and take the Euler-Lagrange residual over non-fixed vertices.
  gradient->setZero(num_unknowns_);
  double el = 0.0, scale = 0.0;
  const Eigen::VectorXd& g = full_gradient_;
  for (int b = 0; b < num_blocks; ++b) {
    const Eigen::Index shape = 3 * static_cast<Eigen::Index>(b) * m;
    for (int v = 0; v < m; ++v) {
      if (fixed_.empty() || !fixed_[v]) {
        el = std::max(el, g.segment<3>(shape + 3 * v).cwiseAbs().maxCoeff());
        scale = std::max(scale, gradient_magnitude_.segment<3>(shape + 3 * v).maxCoeff());
      }
    }
    Restrict(dofs_[b], g.data() + shape, gradient->data() + block_offset_[b]);
  }
  *el_residual = el;
  if (gradient_scale) *gradient_scale = scale;
  return all_finite ? total_energy + dropped_energy_ : std::numeric_limits<double>::infinity();
}

Eigen::VectorXd PathNewtonProblem::CoordinateMagnitudes(const Path& path) const {
  Eigen::VectorXd magnitude(num_unknowns_);
  for (int b = 0; b < num_blocks(); ++b)
    RestrictMagnitudes(dofs_[b], path[shapes_.shape(b)], magnitude.data() + block_offset_[b]);
  return magnitude;
}

void PathNewtonProblem::Step(const Eigen::VectorXd& step, double alpha, Path* path) const {
  for (int b = 0; b < num_blocks(); ++b)
    Prolong(dofs_[b], step.data() + block_offset_[b], alpha, &(*path)[shapes_.shape(b)]);
}

class NewtonSolverState {
 public:
  // The system for `problem` with these settings, fresh or reset (analyses kept).
  NewtonSystem& System(const PathNewtonProblem& problem, NewtonLinearSolver solver, CholeskyOrdering ordering) {
    if (!system_ || &system_->problem() != &problem || system_->solver() != solver || system_->ordering() != ordering)
      system_ = std::make_unique<NewtonSystem>(problem, solver, ordering);
    system_->Reset();
    return *system_;
  }

 private:
  std::unique_ptr<NewtonSystem> system_;
};

PathNewtonCache::PathNewtonCache() : state_(std::make_unique<NewtonSolverState>()) {}
PathNewtonCache::~PathNewtonCache() = default;

PathNewtonProblem& PathNewtonCache::Problem(const Topology& topology, const Material& material, const ShapeGraph& shapes,
                                            std::vector<VertexDofs> dofs, const std::vector<bool>& fixed,
                                            HessianSource source, int num_threads, bool reduce_model) {
  if (problem_ && problem_->Matches(topology, material, shapes, dofs, fixed, source, num_threads, reduce_model)) {
    problem_->Rebind(dofs);
    return *problem_;
  }
  state_ = std::make_unique<NewtonSolverState>();  // its analyses belong to the old pattern
  problem_.reset();
  problem_ = std::make_unique<PathNewtonProblem>(topology, material, shapes, std::move(dofs), fixed, source,
                                                 num_threads, reduce_model);
  return *problem_;
}

namespace {

// CG stops at a residual of this fraction of the requested EL tolerance at the latest:
// a tighter linear solve would only overshoot it.
constexpr double kToleranceForcing = 0.1;
// The forcing of CG once a loose step has been taken back (TakeBackLooseStep).
constexpr double kTightForcing = 1e-12;
// The EL reduction of the last step above which the next one may reuse its Hessian
// (a chord step, see EvaluateNewIterate).
constexpr double kChordReduction = 1e-2;
// The margin by which a chord step's predicted EL must meet the tolerance.
constexpr double kChordSafety = 2.0;
// A predicted decrease below this many ulps of E is not resolved by E.
constexpr double kUnresolvedDecrease = 1e3;
// The line search gives up below this step length.
constexpr double kMinStep = 1e-12;

std::string Format(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.3g", x);
  return buffer;
}

// One iteration's direction and how it was computed.
struct NewtonStep {
  Eigen::VectorXd direction;
  double shift = 0.0;     // the largest diagonal shift of the factorization
  bool newton = true;     // a Newton step (not Gauss-Newton or preconditioned steepest descent)
  bool gauss_newton = false;  // H was not positive definite and J^T J was factorized instead
  double forcing = 0.0;   // CG's relative residual target
  CgResult cg;
};

// MinimizePathEnergyNewton's iteration, one rule per method; the members are the
// state carried from one iteration to the next.
class NewtonMinimizer {
 public:
  NewtonMinimizer(const PathNewtonProblem& problem, Path* path, const NewtonOptions& options,
                  NewtonSolverState* state)
      : problem_(problem), path_(path), options_(options), state_(state) {}

  NewtonReport Run();

 private:
  void Say(const std::string& line) const {
    if (options_.progress) options_.progress(line);
  }
  // Evaluates at the initial path and sets the tolerance with the rounding floor;
  // false if the energy is infinite there.
  bool Start();
  // The stopping tests at the start of an iteration: EL within the requested
  // tolerance, or stalled at its rounding level.
  bool Stopped();
  // continue_to_rounding_floor: the requested tolerance is reached; from here the
  // target is 0 and the iterate of least EL residual is kept.
  void BeginContinuation();
  void KeepBestIterate();
  void FinishContinuation();
  // The factors (fresh or kept) and the direction.
  void ComputeStep(NewtonStep* step);
  bool ReuseFactors() const;
  void FactorizeHessian(NewtonStep* step);
  double Forcing(bool reuse) const;
  // Within the rounding floor: converged if E cannot resolve the step's decrease.
  bool ConvergedAtFloor(double slope);
  // Armijo backtracking from *path_ along the direction; 0 if no step is accepted.
  double LineSearch(const NewtonStep& step, double slope, Path* trial, bool* evaluated);
  // E, the gradient and (unless not needed, or a chord step follows) H at the new iterate.
  void EvaluateNewIterate(const NewtonStep& step, double alpha);
  // A Newton step of loose CG that did not halve EL near the tolerance.
  bool LooseStepFailed(const NewtonStep& step) const;
  // True if the step was a loose one taken back (the path is `previous` again).
  bool TakeBackLooseStep(const NewtonStep& step, double alpha, Path* previous);
  // True if such a step started within the rounding floor: the path is `previous`
  // again and the solve has converged there.
  bool StopAtFloorAfterLooseStep(const NewtonStep& step, double previous_energy, Path* previous);
  void UpdateStall(const NewtonStep& step, double previous_energy);
  void SayIteration(bool chord, const NewtonStep& step, double alpha) const;
  std::string FloorNote() const;
  std::string IndefiniteNote() const;

  const PathNewtonProblem& problem_;
  Path* path_;
  const NewtonOptions& options_;
  NewtonSolverState* state_;
  NewtonSystem* system_ = nullptr;
  std::unique_ptr<NewtonSystem> own_system_;  // without a state
  NewtonReport report_;
  Clock::time_point start_, t_;

  Eigen::VectorXd gradient_;
  // (Evaluate gives both matrices the problem's pattern; the Gauss-Newton one only
  // where H is indefinite.)
  Eigen::SparseMatrix<double> hessian_, gauss_newton_matrix_;
  double energy_ = 0.0, el_ = 0.0;
  double tolerance_ = 0.0;  // the requested one or the rounding floor
  double target_ = 0.0;     // the requested tolerance; 0 once continuing past it
  double floor_ = 0.0;      // the rounding floor at the initial path
  // continue_to_rounding_floor: past the requested tolerance, the best iterate so far.
  bool continuing_ = false;
  Path best_path_;
  double best_energy_ = 0.0, best_el_of_path_ = 0.0, best_residual_ = 0.0, tolerance_el_ = 0.0;
  double initial_gradient_norm_ = 0.0, previous_gradient_norm_ = 0.0;
  double cg_work_since_factorization_ = 0.0;  // kBlockPcg: CG flops with the current factors
  bool last_solve_clean_ = false;             // the last CG solve reached its forcing residual
  bool factors_of_hessian_ = false;           // the factors are H's blocks (not Gauss-Newton)
  // Full Newton steps near the tolerance that no longer halve the residual mean it
  // has reached its rounding level; three in a row end the solve.
  double best_el_ = 0.0;
  int stalled_ = 0;
  double stall_decrease_ = 0.0;  // E's decrease over those steps
  bool tight_forcing_ = false;  // CG forced to kTightForcing (after a loose step was taken back)
  int floor_rejections_ = 0;    // iterates within the floor that E showed not to be minima
  int indefinite_iterations_ = 0;  // H not positive definite (Gauss-Newton or truncated CG steps)
  bool chord_step_ = false;        // hessian_ is the previous iterate's (see EvaluateNewIterate)
};

bool NewtonMinimizer::Start() {
  double scale = 0.0;
  t_ = Clock::now();
  energy_ = problem_.Evaluate(*path_, &gradient_, &el_, &hessian_, &scale);
  report_.seconds_derivatives += SecondsSince(t_);
  if (!std::isfinite(energy_)) {
    report_.termination = Termination::kDegenerate;
    report_.message = "the initial path has a degenerate triangle (infinite energy)";
    report_.energy = energy_;
    report_.seconds_total = SecondsSince(start_);
    return false;
  }
  report_.initial_el_residual = el_;
  // The rounding floor (rounding_floor.h), the Hessian's part at the initial path. That
  // part dominates where |H| is large against the gradient: stiff bending (eta = 1e2
  // on the unit plate, where Newton's quadratic convergence stops far above the
  // gradient's own floor) and tiny deformations (element gradients cancel to ~|d|, H
  // does not).
  const double floor = std::max(GradientRoundingFloor(scale),
                                UpperSymmetricRoundingFloor(hessian_, problem_.CoordinateMagnitudes(*path_)));
  target_ = options_.tolerance;
  floor_ = floor;
  tolerance_ = std::max(target_, floor);
  report_.tolerance = tolerance_;
  initial_gradient_norm_ = gradient_.norm();
  if (!state_) own_system_ = std::make_unique<NewtonSystem>(problem_, options_.linear_solver, options_.ordering);
  system_ = state_ ? &state_->System(problem_, options_.linear_solver, options_.ordering) : own_system_.get();
  best_el_ = el_;
  return true;
}

bool NewtonMinimizer::Stopped() {
  if (el_ <= target_) {
    if (options_.continue_to_rounding_floor && !continuing_) {
      BeginContinuation();
      return false;
    }
    report_.converged = true;
    report_.termination = Termination::kConverged;
    char buffer[200];
    std::snprintf(buffer, sizeof(buffer), "converged: EL residual %.3g <= %.3g", el_, tolerance_);
    report_.message = buffer;
    return true;
  }
  if (stalled_ >= 3) {
    report_.converged = el_ <= 10 * tolerance_;
    report_.termination = Termination::kStalled;
    char buffer[400];
    // Where E resolved the decrease of those steps (above kUnresolvedDecrease ulps),
    // they still made progress: the residual is not at its rounding level but in a
    // valley so ill-conditioned that Newton's steps hardly reduce it (soft
    // near-isometries at small bending weights, whose curvature is of order eta).
    if (stall_decrease_ <= kUnresolvedDecrease * std::numeric_limits<double>::epsilon() * std::abs(energy_)) {
      std::snprintf(buffer, sizeof(buffer), "%s: EL residual %.3g stalled at its rounding level (tolerance %.3g)",
                    report_.converged ? "converged" : "not converged", el_, tolerance_);
    } else {
      std::snprintf(buffer, sizeof(buffer),
                    "%s: EL residual %.3g stalled above the tolerance %.3g while E still fell by %.3g of itself over "
                    "the last %d Newton steps: not its rounding level but an ill-conditioned valley, along which "
                    "Newton's steps make slow progress",
                    report_.converged ? "converged" : "not converged", el_, tolerance_,
                    stall_decrease_ / std::abs(energy_), stalled_);
    }
    report_.message = buffer;
    return true;
  }
  return false;
}

// Newton where H is positive definite; where it is not, the Gauss-Newton matrix
// J^T J (positive semi-definite, definite once the gauge is removed, shifted if
// need be) gives the direction: a shifted indefinite H would only crawl (eta = 1e2
// on the unit plate: the shifts grow by orders of magnitude while EL hardly moves).
// With kBlockPcg (any K), J^T J's diagonal blocks only precondition CG on the
// true H, truncated at negative curvature (at worst the preconditioned steepest
// descent step, which is the block Gauss-Newton step): the positive-curvature part
// of H's model is kept.
void NewtonMinimizer::FactorizeHessian(NewtonStep* step) {
  t_ = Clock::now();
  step->newton = system_->Factorize(hessian_, false, &step->shift);
  factors_of_hessian_ = step->newton;
  ++report_.factorizations;
  report_.seconds_factorization += SecondsSince(t_);
  if (!step->newton) {
    t_ = Clock::now();
    problem_.Evaluate(*path_, &gradient_, &el_, &gauss_newton_matrix_, nullptr, true);
    report_.seconds_derivatives += SecondsSince(t_);
    t_ = Clock::now();
    system_->Factorize(gauss_newton_matrix_, true, &step->shift);
    report_.seconds_factorization += SecondsSince(t_);
    step->gauss_newton = true;
  }
  cg_work_since_factorization_ = 0.0;
}

// kBlockPcg keeps the block factors as long as they precondition well enough: they
// are refreshed once the CG work done since they were computed exceeds the work of
// computing them (a rent-or-buy rule: at most twice the cheaper choice's cost). A
// solve with old factors stops CG at that budget, refactorizes and solves again.
// Solves from a good start then factorize once instead of at every iteration.
// Only after a clean solve: one that met negative curvature or its budget asks for
// fresh factors (and, if H is indefinite, the Gauss-Newton ones); old factors would
// otherwise keep giving truncated, preconditioned steepest-descent steps.
bool NewtonMinimizer::ReuseFactors() const {
  return system_->block_preconditioned() && system_->has_factors() && last_solve_clean_ && factors_of_hessian_ &&
         system_->FactorizationWork() >= kMinReuseRatio * system_->CgIterationWork(hessian_) &&
         cg_work_since_factorization_ < system_->FactorizationWork();
}

// Inexact Newton forcing term: |r| <= eta |g| with eta -> 0 as |g| does.
double NewtonMinimizer::Forcing(bool reuse) const {
  const double gradient_norm = gradient_.norm();
  double forcing = gradient_norm / std::max(initial_gradient_norm_, 1e-300);
  // Old factors: CG stops where it reaches the forcing residual, while fresh ones
  // overshoot it, so the forcing is tightened to the Eisenstat-Walker choice
  // (|g_k| / |g_{k-1}|)^2; without it a solve can end one step short of the tolerance.
  if (reuse && previous_gradient_norm_ > 0.0)
    forcing = std::min(forcing, std::pow(gradient_norm / previous_gradient_norm_, 2));
  // No tighter than reaching the requested tolerance needs: the step's linear model
  // then leaves a residual of a tenth of it (2-norm, above EL's max-norm).
  if (gradient_norm > 0.0) forcing = std::max(forcing, kToleranceForcing * target_ / gradient_norm);
  forcing = std::clamp(forcing, kTightForcing, 0.1);
  if (tight_forcing_) forcing = kTightForcing;
  return forcing;
}

void NewtonMinimizer::ComputeStep(NewtonStep* step) {
  const bool pcg = system_->block_preconditioned();
  const bool reuse = ReuseFactors();
  if (!reuse) FactorizeHessian(step);
  t_ = Clock::now();
  step->forcing = Forcing(reuse);
  previous_gradient_norm_ = gradient_.norm();
  const int unlimited = 10 * static_cast<int>(gradient_.size()) + 10;
  auto budget = [&]() {
    const double left = system_->FactorizationWork() - cg_work_since_factorization_;
    return std::max(1, static_cast<int>(left / system_->CgIterationWork(hessian_)));
  };
  CgResult& cg = step->cg;
  // With kBlockPcg CG runs on the true H (truncated at negative curvature); kCholesky
  // solves with H or, where H is indefinite, the Gauss-Newton matrix.
  step->direction = system_->Solve(pcg || step->newton ? hessian_ : gauss_newton_matrix_, gradient_, step->forcing,
                                   reuse ? budget() : unlimited, &cg);
  report_.cg_iterations += cg.iterations;
  if (pcg) cg_work_since_factorization_ += cg.iterations * system_->CgIterationWork(hessian_);
  if (reuse && !cg.reached && !cg.negative_curvature) {
    report_.seconds_factorization += SecondsSince(t_);
    step->direction = Eigen::VectorXd();  // (solved again below: not kept beside the factorization)
    FactorizeHessian(step);
    t_ = Clock::now();
    step->direction = system_->Solve(hessian_, gradient_, step->forcing, unlimited, &cg);
    report_.cg_iterations += cg.iterations;
    cg_work_since_factorization_ += cg.iterations * system_->CgIterationWork(hessian_);
  }
  // With old factors H's definiteness is not known; the step is a Newton step unless
  // CG stopped at its first direction (then it is preconditioned steepest descent).
  // (Negative curvature met later is typically rounding near the solution.)
  if (reuse && cg.negative_curvature && cg.iterations == 1) step->newton = false;
  last_solve_clean_ = cg.reached && !cg.negative_curvature;
  report_.seconds_factorization += SecondsSince(t_);
}

// Within the rounding floor (above the requested tolerance) the residual says
// nothing more; E does: accept only if E cannot resolve the decrease the step
// predicts. Otherwise the floor hides a point that is not a minimum, and accepting
// it would return it unverified as "converged" (slivers in A, whose floor is far
// above the EL residual; tests/test_extremes.cc).
// While the residual still falls fast (tenfold in the last iteration: Newton's
// quadratic phase) one more step is taken even within the floor, which is a worst
// case: it usually reaches the requested tolerance (the line search accepts a
// full step that lowers EL where E cannot resolve the decrease).
bool NewtonMinimizer::ConvergedAtFloor(double slope) {
  const std::vector<double>& history = report_.el_history;
  const bool falling_fast = history.size() >= 2 && el_ < 0.1 * history[history.size() - 2];
  if (el_ <= tolerance_ && !falling_fast) {
    if (-slope < kUnresolvedDecrease * std::numeric_limits<double>::epsilon() * std::abs(energy_)) {
      report_.converged = true;
      report_.termination = Termination::kRoundingFloor;
      char buffer[200];
      // With slivers, whose |H| grows like 1/gap^3, the floor is a worst case and can be large.
      std::snprintf(buffer, sizeof(buffer),
                    "converged to the rounding floor: EL residual %.3g <= floor %.3g (requested %.3g)", el_,
                    tolerance_, target_);
      report_.message = buffer;
      return true;
    }
    ++floor_rejections_;
  }
  return false;
}

double NewtonMinimizer::LineSearch(const NewtonStep& step, double slope, Path* trial, bool* evaluated) {
  const double slack = RoundingSlack(energy_);
  *evaluated = false;  // gradient_, el_ and hessian_ already hold the trial's
  return Backtrack(kMinStep, [&](double alpha) {
    *trial = *path_;
    problem_.Step(step.direction, alpha, trial);
    const double trial_energy = problem_.Energy(*trial);
    if (SufficientDecrease(trial_energy, energy_, slope, alpha, slack)) return true;
    // Near the minimum the predicted decrease (-slope / 2) can fall below what E
    // resolves (many steps K, tiny gradients): there E says nothing, and a full
    // Newton step is accepted if it reduces the EL residual instead.
    if (alpha == 1.0 && step.newton && std::isfinite(trial_energy) &&
        -slope < kUnresolvedDecrease * std::numeric_limits<double>::epsilon() * std::abs(energy_)) {
      Eigen::VectorXd trial_gradient;
      double trial_el = 0.0;
      const double value = problem_.Evaluate(*trial, &trial_gradient, &trial_el, &hessian_);
      if (trial_el < el_) {
        energy_ = value;
        gradient_.swap(trial_gradient);
        el_ = trial_el;
        *evaluated = true;
        return true;
      }
    }
    return false;
  });
}

// Where quadratic convergence (e_{k+1} = e_k^3 / e_{k-1}^2 from the last two EL
// residuals) predicts the tolerance, the gradient comes first and the Hessian only
// if it is still needed: the last iteration's Hessian would be wasted.
// Where EL now falls at least kChordReduction-fold per step (the quadratic phase,
// the iterates close), the next step may be a chord step: CG on the previous
// iterate's H, still in hessian_, instead of a new one. It converges linearly,
// at about the rate of the last step, so it is taken (the gradient comes first
// here too) if EL fell that much again and that rate predicts the tolerance with
// a margin of kChordSafety. Its EL decides as always; never two chord steps in a
// row.
void NewtonMinimizer::EvaluateNewIterate(const NewtonStep& step, double alpha) {
  t_ = Clock::now();
  const std::vector<double>& history = report_.el_history;
  const bool quadratic = step.newton && alpha == 1.0 && history.size() >= 2;
  const double last = history.back(), before = quadratic ? history[history.size() - 2] : 0.0;
  const bool predicted = quadratic && std::pow(last, 3) <= target_ * std::pow(before, 2);
  const bool chord_possible =
      quadratic && system_->block_preconditioned() && !chord_step_ && last <= kChordReduction * before;
  const bool gradient_first = predicted || chord_possible;
  energy_ = problem_.Evaluate(*path_, &gradient_, &el_, gradient_first ? nullptr : &hessian_);
  const bool chord = chord_possible && el_ > target_ && el_ <= kChordReduction * last &&
                     el_ * (el_ / last) <= target_ / kChordSafety;
  if (gradient_first && el_ > target_ && !chord)
    energy_ = problem_.Evaluate(*path_, &gradient_, &el_, &hessian_);
  chord_step_ = chord;
  report_.chord_iterations += chord;
  report_.seconds_derivatives += SecondsSince(t_);
}

// The loose step of TakeBackLooseStep and StopAtFloorAfterLooseStep: a Newton step
// from near the tolerance (1e3, as for the stall), solved to a loose forcing, that
// does not halve EL.
bool NewtonMinimizer::LooseStepFailed(const NewtonStep& step) const {
  return system_->block_preconditioned() && step.newton && !step.cg.negative_curvature && !tight_forcing_ &&
         step.forcing > kTightForcing && report_.el_history.back() <= 1e3 * tolerance_ && el_ > target_ &&
         el_ > 0.5 * report_.el_history.back();
}

// Where the step started with EL already within its rounding floor (a tolerance
// requested below the floor, or continue_to_rounding_floor), the failed step shows the
// floor reached: a step with CG forced to kTightForcing would cost tens of CG
// iterations to move EL by rounding only. The solve ends here, so gradient_ and
// hessian_ are left as the failed iterate's.
bool NewtonMinimizer::StopAtFloorAfterLooseStep(const NewtonStep& step, double previous_energy, Path* previous) {
  if (!LooseStepFailed(step) || !(report_.el_history.back() <= floor_)) return false;
  const double failed_el = el_;
  *path_ = std::move(*previous);
  energy_ = previous_energy;
  el_ = report_.el_history.back();  // (kept as the best iterate when it was reached, if continuing)
  report_.converged = true;
  report_.termination = Termination::kRoundingFloor;
  char buffer[240];
  std::snprintf(buffer, sizeof(buffer),
                "converged to the rounding floor: EL residual %.3g <= floor %.3g (requested %.3g); the next Newton "
                "step left it at %.3g",
                el_, floor_, target_, failed_el);
  report_.message = buffer;
  Say("newton: at the rounding floor, the last step (EL " + Format(failed_el) + ") taken back");
  return true;
}

// Such a step is taken back, and the rest of the solve forces CG to kTightForcing.
// Where H is ill-conditioned (small bending weights: the soft
// near-isometries), the error H^{-1} r of an inexact step lands in the soft modes
// and moves the iterate far along them; from there even exact Newton steps are cut
// by the line search, so tightening only from the iterate reached does not help
// (plate bent by 0.6, K = 4, eta = 1e-10, tests/test_extremes.cc). Costs one
// evaluation, at most once per solve.
bool NewtonMinimizer::TakeBackLooseStep(const NewtonStep& step, double alpha, Path* previous) {
  if (!LooseStepFailed(step)) return false;
  char buffer[200];
  std::snprintf(buffer, sizeof(buffer), "taken back %3d  EL %.3e  (forcing %.3g, step %.3g): CG forced to %.0e",
                report_.iterations, el_, step.forcing, alpha, kTightForcing);
  Say(buffer);
  tight_forcing_ = true;
  *path_ = std::move(*previous);
  t_ = Clock::now();
  energy_ = problem_.Evaluate(*path_, &gradient_, &el_, &hessian_);
  report_.seconds_derivatives += SecondsSince(t_);
  last_solve_clean_ = false;  // fresh factors of this H
  chord_step_ = false;
  return true;
}

// Steps the line search shortened count too: near the tolerance, a Newton step
// that must be cut while EL does not halve has met the rounding of E and EL, or an
// ill-conditioned valley no step resolves better (plate bent by 0.6, K = 4,
// eta = 1e-7, where steps are otherwise cut for the whole iteration budget).
void NewtonMinimizer::UpdateStall(const NewtonStep& step, double previous_energy) {
  const bool near_tolerance = el_ <= 1e3 * tolerance_;
  stalled_ = step.newton && near_tolerance && el_ > 0.5 * best_el_ ? stalled_ + 1 : 0;
  stall_decrease_ = stalled_ > 0 ? stall_decrease_ + (previous_energy - energy_) : 0.0;
  best_el_ = std::min(best_el_, el_);
}

void NewtonMinimizer::SayIteration(bool chord, const NewtonStep& step, double alpha) const {
  char buffer[200];
  std::snprintf(buffer, sizeof(buffer), "%s %3d  E %.12g  EL %.3e  step %.3g  shift %.2g  cg %d  factorizations %d  (%.2f s)",
                chord ? "chord " : step.newton ? "newton" : "gauss-newton", report_.iterations, energy_, el_, alpha,
                step.shift, report_.cg_iterations, report_.factorizations, SecondsSince(start_));
  Say(buffer);
}

std::string NewtonMinimizer::FloorNote() const {
  if (floor_rejections_ == 0) return "";
  return "; the EL residual was within its rounding floor " + Format(tolerance_) +
         " but E still decreased along Newton's direction, so no iterate is verified (near-degenerate "
         "triangles: a sliver's Hessian grows like 1 / width^3)";
}

std::string NewtonMinimizer::IndefiniteNote() const {
  if (indefinite_iterations_ < std::max(1, report_.iterations / 4)) return "";
  // The cause depends on the problem; the caller names it (interpolation.cc).
  return "; the Hessian was indefinite at " + std::to_string(indefinite_iterations_) + " of " +
         std::to_string(report_.iterations) +
         " iterations (their steps were Gauss-Newton or truncated at negative curvature): the path energy is "
         "not convex along the iterates";
}

// The iterates up to the requested tolerance are those of a solve without the
// continuation (same forcing, same stopping tests), so the iterate returned is never
// less accurate than that solve's: a reference solve cannot end above a default one,
// whatever rounding decides after the tolerance.
void NewtonMinimizer::BeginContinuation() {
  continuing_ = true;
  tolerance_el_ = el_;
  target_ = 0.0;
  tolerance_ = floor_;
  report_.tolerance = tolerance_;
  stalled_ = 0;
  best_el_ = el_;
  best_residual_ = std::numeric_limits<double>::infinity();
  KeepBestIterate();
  char buffer[200];
  std::snprintf(buffer, sizeof(buffer), "EL residual %.3e within the requested tolerance: continuing to the rounding floor %.3e",
                el_, floor_);
  Say(buffer);
}

void NewtonMinimizer::KeepBestIterate() {
  if (!continuing_) return;
  const double residual = options_.continued_residual ? options_.continued_residual(*path_) : el_;
  if (!(residual < best_residual_)) return;
  best_path_ = *path_;
  best_energy_ = energy_;
  best_el_of_path_ = el_;
  best_residual_ = residual;
}

// Whatever ended the continuation (the floor, a stall, the line search, the
// iteration limit), the solve has converged: the best iterate is returned.
void NewtonMinimizer::FinishContinuation() {
  const std::string ending = report_.message;
  *path_ = std::move(best_path_);
  energy_ = best_energy_;
  el_ = best_el_of_path_;
  report_.converged = true;
  report_.termination =
      report_.termination == Termination::kRoundingFloor || report_.termination == Termination::kConverged
          ? Termination::kRoundingFloor
          : Termination::kStalled;
  char buffer[200];
  std::snprintf(buffer, sizeof(buffer),
                "converged: EL residual %.3g (%.3g at the requested tolerance, rounding floor %.3g); continuation ended: ",
                el_, tolerance_el_, floor_);
  report_.message = buffer + ending;
}

NewtonReport NewtonMinimizer::Run() {
  start_ = Clock::now();
  SerialBlas serial_blas(problem_.num_threads());
  if (!Start()) return report_;
  NewtonStep step;
  Path trial;
  for (;;) {
    const bool chord_now = chord_step_;  // this iteration steps on the previous iterate's H
    report_.el_history.push_back(el_);
    if (Stopped()) break;
    if (options_.time_limit_seconds > 0.0 && SecondsSince(start_) >= options_.time_limit_seconds) {
      report_.termination = Termination::kTimeLimit;
      char buffer[120];
      std::snprintf(buffer, sizeof(buffer), "reached the time limit after %d iterations", report_.iterations);
      report_.message = buffer + FloorNote() + IndefiniteNote();
      break;
    }
    step = NewtonStep();
    ComputeStep(&step);
    const double slope = gradient_.dot(step.direction);
    if (ConvergedAtFloor(slope)) break;
    if (report_.iterations >= options_.max_iterations) {
      report_.termination = Termination::kMaxIterations;
      report_.message = "reached the iteration limit (" + std::to_string(options_.max_iterations) + ")" +
                        FloorNote() + IndefiniteNote();
      break;
    }
    if (step.shift > 0) ++report_.shifted_iterations;
    t_ = Clock::now();
    bool evaluated = false;
    const double alpha = LineSearch(step, slope, &trial, &evaluated);
    report_.seconds_line_search += SecondsSince(t_);
    if (alpha == 0.0) {
      report_.termination =
          floor_rejections_ > 0 ? Termination::kRoundingFloorUnverified : Termination::kLineSearchFailed;
      report_.message = "line search failed: no decrease along the Newton direction" + FloorNote() + IndefiniteNote();
      break;
    }
    Path previous = std::move(*path_);  // kept for a loose step that is taken back
    const double previous_energy = energy_;
    *path_ = std::move(trial);
    ++report_.iterations;
    // Counted for the steps taken only, not for one computed at the iteration limit.
    report_.gauss_newton_iterations += step.gauss_newton;
    if (!step.newton || step.cg.negative_curvature) ++indefinite_iterations_;
    if (!evaluated)
      EvaluateNewIterate(step, alpha);
    else
      chord_step_ = false;
    if (StopAtFloorAfterLooseStep(step, previous_energy, &previous)) break;
    if (TakeBackLooseStep(step, alpha, &previous)) continue;
    UpdateStall(step, previous_energy);
    KeepBestIterate();
    SayIteration(chord_now, step, alpha);
  }
  if (continuing_) FinishContinuation();
  report_.indefinite_iterations = indefinite_iterations_;
  report_.el_residual = el_;
  report_.energy = energy_;
  report_.seconds_total = SecondsSince(start_);
  char buffer[200];
  std::snprintf(buffer, sizeof(buffer),
                "newton: %d iterations (%d Gauss-Newton), %.2f s (derivatives %.2f, linear solves %.2f, line search %.2f)",
                report_.iterations, report_.gauss_newton_iterations, report_.seconds_total, report_.seconds_derivatives,
                report_.seconds_factorization, report_.seconds_line_search);
  Say(buffer);
  return report_;
}

}  // namespace

NewtonReport MinimizePathEnergyNewton(const PathNewtonProblem& problem, Path* path, const NewtonOptions& options,
                                      NewtonSolverState* state) {
  return NewtonMinimizer(problem, path, options, state).Run();
}

}  // namespace internal
}  // namespace shellspace
