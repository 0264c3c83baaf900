#include "solvers/anderson.h"

#include <algorithm>
#include <deque>

#include <Eigen/Core>
#include <Eigen/QR>

#include "core/parallel.h"
#include "model/vertex_dofs.h"
#include "solvers/reduced_system.h"

namespace shellspace {
namespace internal {
namespace {

constexpr int kAndersonDepth = 5;
// Give up (and let Newton finish from the best iterate) after this many iterations
// without improving the best residual by kAndersonProgress, or on divergence.
constexpr int kAndersonPatience = 4;
constexpr double kAndersonProgress = 0.9;
constexpr double kAndersonDivergence = 1e3;

}  // namespace

bool SolveMetricAnderson(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                         const VertexDofs& dofs, const ExtrapolationOptions& options, SystemEvaluator* evaluator,
                         MetricFactorization* cholesky, Positions* y, ExtrapolationReport* report, bool* factorized) {
  *factorized = false;
  // P^T G_k P is symmetric only with the same DOFs as equations and unknowns.
  if (GaugeEquivalence(topology, current, fixed, dofs) <= 1e-6) {
    report->termination = Termination::kGaugeRotated;
    report->message = "gauge of the predictor rotated against s_k's";
    return false;
  }
  if (!evaluator->EvaluateJacobianAtRest(current)) {
    report->termination = Termination::kDegenerate;
    report->message = "the metric at s_k is not finite";
    return false;
  }
  report->rounding_floor = RoundingFloor(*evaluator, y->data(), fixed);
  report->tolerance = std::max(report->tolerance, report->rounding_floor);
  const auto factor_start = Clock::now();
  const int n = dofs.num_dofs;
  *factorized = cholesky->Factorize(evaluator->structure(), dofs, *evaluator);
  ++report->factorizations;
  report->seconds_linear_solves += SecondsSince(factor_start);
  if (!*factorized) {
    report->termination = Termination::kSingular;
    report->message = "the metric at s_k is not positive definite";
    return false;
  }
  // The evaluator still holds F at the predictor (EvaluateJacobianAtRest leaves it).
  std::deque<Eigen::VectorXd> step_history, g_history;
  Eigen::VectorXd previous_g;
  Positions best = *y, trial;
  double best_residual = report->residual;
  int stalled = 0;
  for (int iteration = 1; iteration <= options.max_quasi_newton_iterations; ++iteration) {
    const auto linear_start = Clock::now();
    // The chord step of M ~ -G_k (M g = -F): g = -(P^T G_k P)^{-1} (-P^T F).
    const Eigen::VectorXd g = -cholesky->Solve(NegativeReducedResidual(dofs, evaluator->residual()));
    Eigen::VectorXd dz = g;
    if (previous_g.size() > 0) {
      g_history.push_back(g - previous_g);
      while (static_cast<int>(g_history.size()) > kAndersonDepth) {
        g_history.pop_front();
        step_history.pop_front();
      }
      Eigen::MatrixXd dg(n, g_history.size()), dzs(n, g_history.size());
      for (std::size_t i = 0; i < g_history.size(); ++i) {
        dg.col(i) = g_history[i];
        dzs.col(i) = step_history[i];
      }
      const Eigen::VectorXd gamma = dg.colPivHouseholderQr().solve(g);
      if (gamma.allFinite()) dz = g - (dzs + dg) * gamma;
    }
    report->seconds_linear_solves += SecondsSince(linear_start);
    report->iterations = iteration;
    if (!dz.allFinite()) {
      report->termination = Termination::kSingular;
      report->message = "non-finite quasi-Newton step";
      break;
    }
    // A step onto a degenerate triangle (the membrane barrier) is halved; the history
    // restarts from the shortened step.
    constexpr int kMaxHalvings = 10;
    double alpha = 1.0;
    bool finite = false;
    for (int halving = 0;; ++halving) {
      trial = *y;
      Prolong(dofs, dz.data(), alpha, &trial);
      finite = evaluator->Evaluate(trial.data(), false);
      if (finite || halving == kMaxHalvings) break;
      ++report->line_search_backtracks;
      alpha *= 0.5;
    }
    if (!finite) {
      report->termination = Termination::kDegenerate;
      report->message = "every shortened quasi-Newton step is degenerate";
      break;
    }
    if (alpha < 1.0) {
      g_history.clear();
      step_history.clear();
      previous_g.resize(0);
    } else {
      previous_g = g;
      step_history.push_back(dz);
    }
    if (AcceptIterate(*evaluator, fixed, &trial, y, report)) return true;
    if (report->residual < kAndersonProgress * best_residual) {
      best = *y;
      best_residual = report->residual;
      stalled = 0;
    } else if (++stalled >= kAndersonPatience || report->residual > kAndersonDivergence * best_residual) {
      report->termination = Termination::kStalled;
      report->message = "quasi-Newton stalled at residual " + Format("%.3g", best_residual);
      break;
    }
  }
  if (report->residual > best_residual) {
    *y = best;
    report->residual = best_residual;
    evaluator->Evaluate(y->data(), false);
  }
  if (report->message.empty()) {
    report->termination = Termination::kMaxIterations;
    report->message = "quasi-Newton reached its iteration limit";
  }
  return false;
}

}  // namespace internal
}  // namespace shellspace
