#include "calculus/extrapolation_ceres.h"

#include <algorithm>

#include <ceres/ceres.h>

#include "linalg/serial_threads.h"
#include "solvers/ceres_termination.h"
#include "solvers/reduced_system.h"

namespace shellspace {
namespace internal {
namespace {

// Evaluates all elements once per point for the per-vertex cost functions.
class ElementCallback : public ceres::EvaluationCallback {
 public:
  ElementCallback(SystemEvaluator* evaluator, const double* y, int size) : evaluator_(evaluator), y_(y), point_(size) {}

  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override {
    if (new_evaluation_point) have_values_ = have_jacobians_ = false;
    if (have_values_ && (have_jacobians_ || !evaluate_jacobians)) return;
    ok_ = evaluator_->Evaluate(y_, evaluate_jacobians);
    have_values_ = true;
    have_jacobians_ = evaluate_jacobians;
    std::copy(y_, y_ + point_.size(), point_.begin());
  }

  bool ok() const { return ok_; }
  // True if the cached values belong to the positions now in y.
  bool AtCurrentPoint() const { return have_values_ && ok_ && std::equal(point_.begin(), point_.end(), y_); }
  const SystemEvaluator& evaluator() const { return *evaluator_; }

 private:
  SystemEvaluator* evaluator_;
  const double* y_;
  std::vector<double> point_;
  bool have_values_ = false, have_jacobians_ = false, ok_ = false;
};

// F's 3 components at one vertex, over the blocks of the vertices it couples to.
class VertexResidual : public ceres::CostFunction {
 public:
  VertexResidual(const ElementCallback* callback, int vertex) : callback_(callback), vertex_(vertex) {
    set_num_residuals(3);
    mutable_parameter_block_sizes()->assign(callback->evaluator().structure().graph().num_neighbours(vertex), 3);
  }

  bool Evaluate(double const* const*, double* residuals, double** jacobians) const override {
    if (!callback_->ok()) return false;
    const SystemEvaluator& evaluator = callback_->evaluator();
    const Eigen::VectorXd& f = evaluator.residual();
    for (int c = 0; c < 3; ++c) residuals[c] = f[3 * vertex_ + c];
    if (jacobians != nullptr) {
      const int first = evaluator.structure().graph().neighbour_begin(vertex_);
      for (std::size_t j = 0; j < parameter_block_sizes().size(); ++j)
        if (jacobians[j] != nullptr) std::copy_n(evaluator.block(first + static_cast<int>(j)), 9, jacobians[j]);
    }
    return true;
  }

 private:
  const ElementCallback* callback_;
  int vertex_;
};

// Stops Ceres when |F|_inf reaches the tolerance; records the residual history.
class ResidualCallback : public ceres::IterationCallback {
 public:
  ResidualCallback(const ElementCallback* elements, SystemEvaluator* evaluator, const double* y,
                   const std::vector<bool>& fixed, ExtrapolationReport* report)
      : elements_(elements), evaluator_(evaluator), y_(y), fixed_(fixed), report_(report) {}

  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (!have_floor_ && evaluator_->has_jacobian()) {
      // Ceres has evaluated the Jacobian (at the predictor, before iteration 0's call).
      have_floor_ = true;
      report_->rounding_floor = RoundingFloor(*evaluator_, y_, fixed_);
      report_->tolerance = std::max(report_->tolerance, report_->rounding_floor);
    }
    if (summary.iteration == 0)
      return report_->residual <= report_->tolerance ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
    if (!summary.step_is_successful) {
      ++report_->line_search_backtracks;
      return ceres::SOLVER_CONTINUE;
    }
    if (!elements_->AtCurrentPoint()) evaluator_->Evaluate(y_, false);
    report_->residual = ResidualNorm(evaluator_->residual(), fixed_);
    report_->residual_history.push_back(report_->residual);
    return report_->residual <= report_->tolerance ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  const ElementCallback* elements_;
  SystemEvaluator* evaluator_;
  const double* y_;
  const std::vector<bool>& fixed_;
  ExtrapolationReport* report_;
  bool have_floor_ = false;
};

}  // namespace

void SolveStepCeres(const std::vector<bool>& fixed, const VertexDofs& dofs, const ExtrapolationOptions& options,
                    SystemEvaluator* evaluator, Positions* y, ExtrapolationReport* report) {
  const ElementGraph& graph = evaluator->structure().graph();
  ElementCallback elements(evaluator, y->data(), static_cast<int>(y->size()));
  ceres::Problem::Options problem_options;
  problem_options.evaluation_callback = &elements;
  ceres::Problem problem(problem_options);
  for (int v = 0; v < graph.num_vertices(); ++v) {
    if (IsFixed(fixed, v)) continue;
    std::vector<double*> blocks;
    for (int slot = 0; slot < graph.num_neighbours(v); ++slot) blocks.push_back(y->data() + 3 * graph.neighbour(v, slot));
    problem.AddResidualBlock(new VertexResidual(&elements, v), nullptr, blocks);
  }
  ApplyVertexDofs(dofs, y->data(), &problem);

  ResidualCallback residual_callback(&elements, evaluator, y->data(), fixed, report);
  ceres::Solver::Options solver_options;
  solver_options.minimizer_type = ceres::TRUST_REGION;
  solver_options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  // A huge trust region makes the LM step the Gauss-Newton step (damping 1e-16 of
  // the diagonal); it shrinks only after a failed step (e.g. a degenerate triangle).
  solver_options.initial_trust_region_radius = 1e16;
  solver_options.max_trust_region_radius = 1e16;
  solver_options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver_options.num_threads = evaluator->num_threads();
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = 0.0;
  solver_options.gradient_tolerance = 0.0;
  solver_options.parameter_tolerance = 0.0;
  solver_options.update_state_every_iteration = true;
  solver_options.callbacks.push_back(&residual_callback);
  solver_options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  SolveCeres(solver_options, &problem, &summary);
  report->iterations = static_cast<int>(summary.iterations.size()) - 1;
  report->seconds_linear_solves = summary.linear_solver_time_in_seconds;
  // Ceres leaves its best (last accepted) point in y.
  if (!elements.AtCurrentPoint()) evaluator->Evaluate(y->data(), false);
  report->residual = ResidualNorm(evaluator->residual(), fixed);
  report->converged = report->residual <= report->tolerance;
  report->termination = report->converged ? Termination::kConverged : internal::CeresTermination(summary);
  report->message = report->converged ? "converged" : "ceres: " + summary.message;
}

}  // namespace internal
}  // namespace shellspace
