#include "solvers/extrapolation_newton.h"

#include <algorithm>
#include <cmath>

#include <string>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <unsupported/Eigen/IterativeSolvers>

#include "core/parallel.h"
#include "linalg/umfpack_lu.h"
#include "model/vertex_dofs.h"
#include "solvers/reduced_system.h"

namespace shellspace {
namespace internal {
namespace {

// The reduced Jacobian Q^T M P in compressed-column form, pattern built once per step.
class ReducedJacobian {
 public:
  ReducedJacobian(const SystemStructure& structure, const VertexDofs& rows, const VertexDofs& cols)
      : structure_(structure), rows_(rows), cols_(cols) {
    const ElementGraph& graph = structure.graph();
    const int m = structure.num_vertices();
    n_ = cols.num_dofs;
    map_.assign(9 * static_cast<std::size_t>(structure.num_blocks()), -1);
    ap_.assign(n_ + 1, 0);
    ai_.reserve(9 * static_cast<std::size_t>(structure.num_blocks()));
    int nnz = 0;
    // Column block b lists the row blocks a of the blocks (a, b); the block pattern
    // is symmetric, so they are row b's columns, ascending.
    for (int b = 0; b < m; ++b) {
      for (int jj = 0; jj < cols.dims[b]; ++jj) {
        ap_[cols.offset[b] + jj] = nnz;
        for (int slot = 0; slot < graph.num_neighbours(b); ++slot) {
          const int a = graph.neighbour(b, slot);
          const int block = graph.neighbour_begin(a) + graph.FindSlot(a, b);
          for (int ii = 0; ii < rows.dims[a]; ++ii) {
            ai_.push_back(rows.offset[a] + ii);
            map_[9 * static_cast<std::size_t>(block) + 3 * ii + jj] = nnz++;
          }
        }
      }
    }
    ap_[n_] = nnz;
    ax_.assign(nnz, 0.0);
    identity_.resize(m);
    for (int v = 0; v < m; ++v)
      identity_[v] = rows.dims[v] == 3 && cols.dims[v] == 3 && rows.basis[v] == Eigen::Matrix3d::Identity() &&
                     cols.basis[v] == Eigen::Matrix3d::Identity();
  }

  int size() const { return n_; }

  // Q^T M P, times `scale`.
  void Assemble(const SystemEvaluator& evaluator, double scale = 1.0) {
    // Rows in parallel: every block has its own value positions.
    ParallelFor(evaluator.num_threads(), structure_.num_vertices(), [&](int, int begin, int end) {
      for (int a = begin; a < end; ++a) AssembleRow(evaluator, scale, a);
    });
  }

  // -Q^T F.
  Eigen::VectorXd NegativeReducedResidual(const Eigen::VectorXd& f) const {
    return internal::NegativeReducedResidual(rows_, f);
  }

  const std::vector<int>& ap() const { return ap_; }
  const std::vector<int>& ai() const { return ai_; }
  const std::vector<double>& ax() const { return ax_; }

 private:
  void AssembleRow(const SystemEvaluator& evaluator, double scale, int a) {
    if (rows_.dims[a] == 0) return;
    const ElementGraph& graph = structure_.graph();
    for (int slot = 0; slot < graph.num_neighbours(a); ++slot) {
      const int k = graph.neighbour_begin(a) + slot, b = graph.neighbour(a, slot);
      if (cols_.dims[b] == 0) continue;
      const double* block = evaluator.block(k);
      const int* map = map_.data() + 9 * static_cast<std::size_t>(k);
      if (identity_[a] && identity_[b]) {
        for (int i = 0; i < 9; ++i) ax_[map[i]] = scale * block[i];
        continue;
      }
      const Eigen::Matrix3d reduced = rows_.basis[a].transpose() *
                                      Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(block) *
                                      cols_.basis[b];
      for (int ii = 0; ii < rows_.dims[a]; ++ii)
        for (int jj = 0; jj < cols_.dims[b]; ++jj) ax_[map[3 * ii + jj]] = scale * reduced(ii, jj);
    }
  }

  const SystemStructure& structure_;
  const VertexDofs& rows_;
  const VertexDofs& cols_;
  int n_ = 0;
  std::vector<int> ap_, ai_;
  std::vector<double> ax_;
  std::vector<int> map_;
  std::vector<bool> identity_;
};

// With ExtrapolationOptions::reuse_factorization: a new Jacobian and LU cost about as
// much as this many iterations with the old LU (one values-only evaluation and one
// solve each). The next iteration refactorizes only if the chord steps, at their last
// contraction rate, would need more than that (plus the ~3 iterations after a
// refresh) to reach the tolerance, if a step contracted by less than
// kStaleContraction, or if it needed the line search.
constexpr double kRefreshCost = 20.0;
constexpr double kStaleContraction = 0.9;

bool RefreshFactorization(double previous_residual, double residual, double tolerance, double alpha) {
  if (alpha < 1.0) return true;
  const double contraction = residual / previous_residual;
  if (!(contraction < kStaleContraction)) return true;
  if (contraction <= 0.0) return false;
  const double remaining = std::log(tolerance / residual) / std::log(contraction);
  return remaining > kRefreshCost + 3.0;
}

// The linear solver of a Newton iteration: Prepare once per fresh Jacobian (just
// assembled into `jacobian`), then Solve jacobian dz = rhs.
class StepLinearSolver {
 public:
  virtual ~StepLinearSolver() = default;
  virtual bool Prepare(const ReducedJacobian& jacobian) = 0;
  // `forcing`: the relative residual an iterative solve may leave (ignored by a direct one).
  virtual bool Solve(const Eigen::VectorXd& rhs, double forcing, Eigen::VectorXd* dz) = 0;
  // Why the last Prepare or Solve failed.
  virtual std::string Failure() const = 0;
  // Whether a kept factorization can serve later iterations (chord steps).
  virtual bool CanReuse() const = 0;
};

class LuSolver final : public StepLinearSolver {
 public:
  explicit LuSolver(ExtrapolationReport* report) : report_(report) {}
  bool Prepare(const ReducedJacobian& jacobian) override {
    ++report_->factorizations;
    return lu_.Factorize(jacobian.size(), jacobian.ap().data(), jacobian.ai().data(), jacobian.ax().data());
  }
  bool Solve(const Eigen::VectorXd& rhs, double, Eigen::VectorXd* dz) override { return lu_.Solve(rhs, dz); }
  std::string Failure() const override {
    return "the reduced Jacobian is singular (UMFPACK rcond " + Format("%.3g", lu_.rcond()) + ")";
  }
  bool CanReuse() const override { return true; }

 private:
  ExtrapolationReport* report_;
  UmfpackLu lu_;
};

// Eigen's GMRES preconditioner interface around the metric Cholesky: M ~ -G_k, so the
// preconditioner applies -(P^T G_k P)^{-1}.
class MetricPreconditioner {
 public:
  using Scalar = double;
  using RealScalar = double;
  using StorageIndex = int;
  enum { ColsAtCompileTime = Eigen::Dynamic, MaxColsAtCompileTime = Eigen::Dynamic };
  template <typename Matrix>
  MetricPreconditioner& analyzePattern(const Matrix&) { return *this; }
  template <typename Matrix>
  MetricPreconditioner& factorize(const Matrix&) { return *this; }
  template <typename Matrix>
  MetricPreconditioner& compute(const Matrix&) { return *this; }
  Eigen::VectorXd solve(const Eigen::VectorXd& b) const { return -cholesky->Solve(b); }
  Eigen::ComputationInfo info() const { return Eigen::Success; }
  MetricFactorization* cholesky = nullptr;
};

// GMRES on the reduced Jacobian, left-preconditioned by the metric Cholesky of s_k
// that the quasi-Newton iteration factorized. Its stopping test is the preconditioned
// residual relative to the right-hand side's, i.e. the step's error in the metric's
// norm.
class KrylovSolver final : public StepLinearSolver {
 public:
  KrylovSolver(MetricFactorization* cholesky, ExtrapolationReport* report) : report_(report) {
    gmres_.preconditioner().cholesky = cholesky;
    gmres_.set_restart(kRestart);
    gmres_.setMaxIterations(kMaxIterations);
  }
  bool Prepare(const ReducedJacobian& jacobian) override {
    matrix_ = Eigen::Map<const Eigen::SparseMatrix<double>>(jacobian.size(), jacobian.size(),
                                                            static_cast<Eigen::Index>(jacobian.ax().size()),
                                                            jacobian.ap().data(), jacobian.ai().data(),
                                                            jacobian.ax().data());
    gmres_.compute(matrix_);
    return true;
  }
  bool Solve(const Eigen::VectorXd& rhs, double forcing, Eigen::VectorXd* dz) override {
    gmres_.setTolerance(forcing);
    *dz = gmres_.solve(rhs);
    report_->krylov_iterations += static_cast<int>(gmres_.iterations());
    achieved_ = gmres_.error();
    // An unfinished solve that has cut the residual by kUsable is still a good inexact
    // Newton direction; the line search judges it.
    return gmres_.info() == Eigen::Success || achieved_ <= kUsable;
  }
  std::string Failure() const override {
    return "GMRES stopped after " + std::to_string(kMaxIterations) + " iterations at relative residual " +
           Format("%.3g", achieved_);
  }
  bool CanReuse() const override { return false; }

 private:
  // A good preconditioner needs a few tens of iterations; a solve that needs more
  // than kMaxIterations costs more than the LU it replaces.
  static constexpr int kRestart = 60;
  static constexpr int kMaxIterations = 120;
  static constexpr double kUsable = 0.1;
  ExtrapolationReport* report_;
  Eigen::SparseMatrix<double> matrix_;
  Eigen::GMRES<Eigen::SparseMatrix<double>, MetricPreconditioner> gmres_;
  double achieved_ = 0.0;
};

// Inexact Newton's forcing term (Eisenstat and Walker's choice 2, safeguarded): tight
// near the root, never tighter than the stopping tolerance needs, and at most 1e-3:
// a Jacobian evaluation costs as much as a few tens of GMRES iterations, so Newton
// steps close to exact, which save Jacobians, pay.
double ForcingTerm(double previous_forcing, double previous_residual, double residual, double tolerance) {
  constexpr double kMax = 1e-3, kMin = 1e-10;
  double forcing = kMax;
  if (previous_residual > 0.0) {
    forcing = 0.9 * (residual / previous_residual) * (residual / previous_residual);
    // Do not let it drop abruptly while the previous one was large.
    forcing = std::max(forcing, 0.9 * previous_forcing * previous_forcing);
  }
  forcing = std::min(forcing, kMax);
  return std::max({forcing, kMin, 0.5 * tolerance / residual});
}

// Newton's method on Q^T F = 0 with Armijo backtracking on 1/2 |F|^2. Returns whether
// it converged; otherwise y is its last accepted iterate and the report says why.
bool SolveNewton(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                 const VertexDofs& dofs, const ExtrapolationOptions& options, bool reuse, SystemEvaluator* evaluator,
                 StepLinearSolver* solver, Positions* y, ExtrapolationReport* report) {
  // Equations P^T F: the same DOFs as the unknowns (a structurally symmetric reduced
  // Jacobian, which UMFPACK factorizes with a symmetric ordering). That is equivalent
  // to F = 0 unless the gauge triangle of the predictor is rotated by ~90 degrees
  // against s_k's; then the gauge chosen on s_k serves as equations instead.
  const bool symmetric = GaugeEquivalence(topology, current, fixed, dofs) > 1e-6;
  const VertexDofs equations = symmetric ? dofs : ChooseVertexDofs(topology, current, fixed);
  if (equations.num_dofs != dofs.num_dofs)
    throw Error("extrapolation: internal error: gauge of s_k and of the predictor differ in size");
  ReducedJacobian jacobian(evaluator->structure(), equations, dofs);
  const int first_iteration = report->iterations;  // after a quasi-Newton attempt
  constexpr double kArmijo = 1e-4;
  constexpr int kMaxHalvings = 20;  // alpha >= 2^-20 ~ 1e-6
  double merit = Merit(evaluator->residual(), fixed);
  bool refresh = true;  // evaluate the Jacobian and prepare its solves in this iteration
  double forcing = 0.0, previous_residual = 0.0;
  Positions trial;
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    if (refresh) {
      if (!evaluator->Evaluate(y->data(), true)) {
        report->termination = Termination::kDegenerate;
        report->message = "evaluation failed at an accepted iterate";
        return false;
      }
      if (iteration == 1) {
        report->rounding_floor = std::max(report->rounding_floor, RoundingFloor(*evaluator, y->data(), fixed));
        report->tolerance = std::max(report->tolerance, report->rounding_floor);
        if (report->residual <= report->tolerance) {
          report->converged = true;
          report->termination = Termination::kConverged;
          report->message = "converged (at the predictor)";
          return true;
        }
      }
    }
    forcing = ForcingTerm(forcing, previous_residual, report->residual, report->tolerance);
    const auto linear_start = Clock::now();
    bool solved = true;
    if (refresh) {
      jacobian.Assemble(*evaluator);
      solved = solver->Prepare(jacobian);
    }
    Eigen::VectorXd dz;
    solved = solved && solver->Solve(jacobian.NegativeReducedResidual(evaluator->residual()), forcing, &dz) &&
             dz.allFinite();
    report->seconds_linear_solves += SecondsSince(linear_start);
    report->iterations = first_iteration + iteration;
    if (!solved) {
      report->termination = Termination::kSingular;
      report->message = solver->Failure();
      return false;
    }
    // Armijo backtracking on 1/2 |F|^2 (the Newton step is a descent direction with
    // directional derivative -|F|^2, an inexact one with at most -(1 - forcing)|F|^2
    // in the metric's norm); degenerate trial shapes count as failures.
    double alpha = 1.0;
    bool accepted = false;
    for (int halving = 0; halving <= kMaxHalvings; ++halving, alpha *= 0.5) {
      trial = *y;
      Prolong(dofs, dz.data(), alpha, &trial);
      if (evaluator->Evaluate(trial.data(), false)) {
        const double trial_merit = Merit(evaluator->residual(), fixed);
        if (trial_merit <= (1.0 - 2.0 * kArmijo * alpha) * merit) {
          accepted = true;
          merit = trial_merit;
          break;
        }
      }
      ++report->line_search_backtracks;
    }
    if (!accepted) {
      if (!refresh) {
        refresh = true;  // a stale factorization's step: retry from y with a fresh Jacobian
        continue;
      }
      report->termination = Termination::kLineSearchFailed;
      report->message = "line search failed at residual " + Format("%.3g", report->residual) + " (tolerance " +
                        Format("%.3g", report->tolerance) + ")";
      evaluator->Evaluate(y->data(), false);
      return false;
    }
    previous_residual = report->residual;
    if (AcceptIterate(*evaluator, fixed, &trial, y, report)) return true;
    refresh = !(reuse && solver->CanReuse()) ||
              RefreshFactorization(previous_residual, report->residual, report->tolerance, alpha);
  }
  report->termination = Termination::kMaxIterations;
  report->message = "reached the iteration limit (" + std::to_string(options.max_iterations) + ") at residual " +
                    Format("%.3g", report->residual) + " (tolerance " + Format("%.3g", report->tolerance) + ")";
  return false;
}

}  // namespace

void SolveNewtonLu(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                   const VertexDofs& dofs, const ExtrapolationOptions& options, SystemEvaluator* evaluator,
                   Positions* y, ExtrapolationReport* report) {
  LuSolver lu(report);
  SolveNewton(topology, current, fixed, dofs, options, options.reuse_factorization, evaluator, &lu, y, report);
}

bool SolveNewtonKrylov(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                       const VertexDofs& dofs, const ExtrapolationOptions& options, SystemEvaluator* evaluator,
                       MetricFactorization* cholesky, Positions* y, ExtrapolationReport* report) {
  KrylovSolver krylov(cholesky, report);
  return SolveNewton(topology, current, fixed, dofs, options, false, evaluator, &krylov, y, report);
}

}  // namespace internal
}  // namespace shellspace
