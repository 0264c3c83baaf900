#include "shellspace/transport.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <utility>

#include <Eigen/SVD>
#include <ceres/ceres.h>

#include "calculus/interpolation_cache.h"
#include "core/parallel.h"
#include "solvers/ceres_termination.h"
#include "solvers/path_newton.h"
#include "solvers/reduced_system.h"
#include "linalg/serial_threads.h"
#include "shellspace/eigenmodes.h"
#include "shellspace/gauge.h"

namespace shellspace {
namespace {

using internal::Clock;
using internal::SecondsSince;

void CheckShape(const Topology& topology, const Positions& shape, const char* what) {
  if (shape.rows() != topology.num_vertices)
    throw Error(std::string("transport: ") + what + " has " + std::to_string(shape.rows()) +
                " vertices, the topology " + std::to_string(topology.num_vertices));
  if (!shape.allFinite()) throw Error(std::string("transport: ") + what + " has non-finite coordinates");
}

void CheckOptions(const Topology& topology, const TransportOptions& options) {
  if (options.num_steps < 2 || options.num_steps % 2 != 0)
    throw Error("transport: the parallelogram's steps K must be even and >= 2 (its diagonals share their "
                "midpoint shape), got " + std::to_string(options.num_steps));
  if (options.epsilon && !(*options.epsilon > 0.0 && *options.epsilon <= 1.0))
    throw Error("transport: epsilon must be in (0, 1], got " + std::to_string(*options.epsilon));
  if (!(options.epsilon_tolerance > 0.0) || !std::isfinite(options.epsilon_tolerance))
    throw Error("transport: epsilon_tolerance must be finite and > 0, got " +
                std::to_string(options.epsilon_tolerance));
  options.fixed.ValidateLinear(topology.num_vertices, "transport");
}

InterpolationOptions GeodesicOptions(const TransportOptions& options) {
  InterpolationOptions interpolation = options.interpolation;
  interpolation.fixed = options.fixed;
  interpolation.progress = nullptr;
  return interpolation;
}

// `guess` moved so that its ends are `first` and `last`: shape k gets the linear blend
// of the two end displacements added (the ladder's geodesics move smoothly).
Path ShiftedGuess(const Path& guess, const Positions& first, const Positions& last) {
  const int num_steps = static_cast<int>(guess.size()) - 1;
  Path path(guess.size());
  const Positions d0 = first - guess.front(), d1 = last - guess.back();
  for (int k = 0; k <= num_steps; ++k) path[k] = guess[k] + Blend(d0, d1, double(k) / num_steps);
  path.front() = first;
  path.back() = last;
  return path;
}

// The geodesic first -> last: with Newton from `guess` shifted onto the ends if given
// (InterpolationOptions::initial_guess), else by Interpolate's own initial path; its
// Newton structure kept in `cache`.
Path SolveGeodesic(const Topology& topology, const Positions& first, const Positions& last, int num_steps,
                   const Material& material, const InterpolationOptions& options, const Path* guess,
                   InterpolationReport* report, internal::PathNewtonCache* cache) {
  if (guess && static_cast<int>(guess->size()) == num_steps + 1 && options.solver == InterpolationSolver::kNewton) {
    InterpolationOptions warm = options;
    warm.initial_guess = ShiftedGuess(*guess, first, last);
    return internal::Interpolate(topology, first, last, num_steps, material, warm, report, cache);
  }
  return internal::Interpolate(topology, first, last, num_steps, material, options, report, cache);
}

double WeightedNorm(const Positions& d, const Eigen::VectorXd& weights) {
  return std::sqrt((d.rowwise().squaredNorm().transpose().array() * weights.transpose().array()).sum());
}

}  // namespace

Positions RigidlyAligned(const Positions& moving, const Positions& target, const Eigen::VectorXd& weights_in) {
  if (moving.rows() != target.rows() || moving.rows() == 0)
    throw Error("rigid alignment: the shapes must have the same, non-zero number of vertices");
  const Eigen::VectorXd weights = weights_in.size() == 0 ? Eigen::VectorXd::Ones(moving.rows()) : weights_in;
  if (weights.size() != moving.rows() || !(weights.minCoeff() >= 0) || !(weights.sum() > 0))
    throw Error("rigid alignment: one non-negative weight per vertex, not all zero");
  const Eigen::RowVector3d cm = weights.transpose() * moving / weights.sum();
  const Eigen::RowVector3d ct = weights.transpose() * target / weights.sum();
  const Eigen::MatrixXd m0 = moving.rowwise() - cm, t0 = target.rowwise() - ct;
  const Eigen::Matrix3d covariance = m0.transpose() * weights.asDiagonal() * t0;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(covariance, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixV() * svd.matrixU().transpose()).determinant() < 0 ? -1.0 : 1.0;
  const Eigen::Matrix3d rotation = svd.matrixV() * d * svd.matrixU().transpose();  // target ~ R moving
  Positions aligned = (m0 * rotation.transpose()).rowwise() + ct;
  return aligned;
}

Path Geodesic(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
              const Material& material, const TransportOptions& options, InterpolationReport* report) {
  return Interpolate(topology, a, b, num_steps, material, GeodesicOptions(options), report);
}

namespace {

// The extrapolation options of a parallelogram's step (iv).
ExtrapolationOptions ParallelogramExtrapolation(const TransportOptions& options) {
  ExtrapolationOptions extrapolation = options.extrapolation;
  extrapolation.fixed = options.fixed;
  extrapolation.progress = nullptr;
  return extrapolation;
}

// The solvers of a parallelogram's steps, with what they keep between solves (structure,
// orderings, symbolic analyses); a transport keeps one set for all its rungs.
struct LadderSolvers {
  LadderSolvers(const Topology& topology, const Material& material, const TransportOptions& options)
      : extrapolator(topology, material, ParallelogramExtrapolation(options)) {}
  Extrapolator extrapolator;
  internal::PathNewtonCache diagonal, half;  // (i) and (iii)
};

// GeodesicParallelogram with the steps solved by `solvers` (built for `options`).
Positions Parallelogram(const Topology& topology, const Positions& a, const Positions& b, const Positions& c,
                        const Material& material, const TransportOptions& options, LadderSolvers* solvers,
                        ParallelogramReport* report_out, ParallelogramPaths* paths_out,
                        const ParallelogramPaths* guess) {
  const Clock::time_point start = Clock::now();
  CheckShape(topology, a, "s_A");
  CheckShape(topology, b, "s_B");
  CheckShape(topology, c, "s_C");
  const int num_steps = options.num_steps, half = options.num_steps / 2;
  // The parallelogram's geodesics are short (a variation's length), so their linear
  // blends are close to them and coarse to fine costs more than it saves.
  InterpolationOptions interpolation = GeodesicOptions(options);
  interpolation.coarse_to_fine = false;
  ParallelogramReport report;
  ParallelogramPaths paths;
  // (i), (ii): the diagonal s_C -> s_B and its midpoint.
  paths.diagonal = SolveGeodesic(topology, c, b, num_steps, material, interpolation,
                                 guess ? &guess->diagonal : nullptr, &report.diagonal, &solvers->diagonal);
  const Positions x = paths.diagonal[half];
  // (iii): s_A -> s_x.
  Path half_guess;
  if (guess && static_cast<int>(guess->other.size()) == num_steps + 1)
    half_guess.assign(guess->other.begin(), guess->other.begin() + half + 1);
  paths.other = SolveGeodesic(topology, a, x, half, material, interpolation, half_guess.empty() ? nullptr : &half_guess,
                              &report.half, &solvers->half);
  // (iv): K/2 extrapolation steps continue it through s_x.
  bool converged = report.diagonal.converged && report.half.converged;
  for (int j = 0; j < half; ++j) {
    ExtrapolationReport step;
    const int k = static_cast<int>(paths.other.size()) - 1;
    paths.other.push_back(solvers->extrapolator.Step(paths.other[k - 1], paths.other[k], &step));
    converged = converged && step.converged;
    report.extrapolation.push_back(std::move(step));
  }
  if (!options.fixed.Any()) paths.other.back() = RigidlyAligned(paths.other.back(), b + c - a);
  report.converged = converged;
  report.termination = !report.diagonal.converged ? report.diagonal.termination
                       : !report.half.converged   ? report.half.termination
                                                  : Termination::kConverged;
  for (const ExtrapolationReport& step : report.extrapolation)
    if (report.termination == Termination::kConverged && !step.converged) report.termination = step.termination;
  std::string failed;
  if (!report.diagonal.converged) failed += " diagonal (" + report.diagonal.message + ")";
  if (!report.half.converged) failed += " half diagonal (" + report.half.message + ")";
  for (size_t j = 0; j < report.extrapolation.size(); ++j)
    if (!report.extrapolation[j].converged)
      failed += " extrapolation step " + std::to_string(j + 1) + " (" + report.extrapolation[j].message + ")";
  report.message = converged ? "converged" : "not converged:" + failed;
  report.seconds = SecondsSince(start);
  const Positions d = paths.other.back();
  if (report_out) *report_out = std::move(report);
  if (paths_out) *paths_out = std::move(paths);
  return d;
}

// The largest 1-2-5 value (1, 0.5, 0.2, 0.1, 0.05, ...) <= x.
double RoundDown125(double x) {
  const double decade = std::pow(10.0, std::floor(std::log10(x)));
  for (const double mantissa : {5.0, 2.0, 1.0})
    if (mantissa * decade <= x * (1.0 + 1e-12)) return mantissa * decade;
  return decade;
}

// One rung's parallelogram at a trial eps, kept for the ladder if eps is chosen.
struct FirstRung {
  double epsilon = 0.0;
  Positions shape;  // s'_1
  ParallelogramReport report;
  ParallelogramPaths paths;
};

// The automatic eps (TransportOptions::epsilon unset; see transport.h): trial first
// rungs at eps and eps / 2 until the estimated error passes. Fills result's epsilon,
// epsilon_error and epsilon_trials and returns the chosen eps's first rung.
FirstRung ChooseEpsilon(const Topology& topology, const Path& path, const Positions& variation_shape,
                        const Material& material, const TransportOptions& options, LadderSolvers* solvers,
                        TransportResult* result) {
  constexpr double kMinEpsilon = TransportOptions::kMinimumAutomaticEpsilon;
  constexpr int kMaxTrials = 4;
  const int num_rungs = static_cast<int>(path.size()) - 1;
  const Positions variation = variation_shape - path[0];
  const double norm = variation.norm();
  auto rung = [&](double eps) {
    FirstRung r;
    r.epsilon = eps;
    r.shape = Parallelogram(topology, path[0], path[1], path[0] + eps * variation, material, options, solvers,
                            &r.report, &r.paths, nullptr);
    ++result->epsilon_trials;
    return r;
  };
  FirstRung trial = rung(1.0);
  if (norm == 0.0) {
    result->epsilon = 1.0;
    result->epsilon_error = 0.0;
    return trial;
  }
  // The trial with the smallest estimate, where none meets the target (at the smallest
  // eps the solves' own errors, amplified by 1 / eps, can dominate the estimate).
  FirstRung best;
  double best_error = std::numeric_limits<double>::infinity();
  for (int round = 1;; ++round) {
    FirstRung half = rung(trial.epsilon / 2.0);
    // The two scaled-back shapes at s_1, compared modulo a rigid motion where no vertex
    // is fixed (a variation is defined modulo rigid motions).
    const Positions at_trial = path[1] + (trial.shape - path[1]) / trial.epsilon;
    Positions at_half = path[1] + (half.shape - path[1]) / half.epsilon;
    if (!options.fixed.Any()) at_half = RigidlyAligned(at_half, at_trial);
    const Positions difference = at_trial - at_half;
    const double error = num_rungs * 2.0 * difference.norm() / norm;
    if (options.progress) {
      char line[160];
      std::snprintf(line, sizeof(line), "epsilon %g: estimated error of the transported variation %.3g (target %.3g)",
                    trial.epsilon, error, options.epsilon_tolerance);
      options.progress(line);
    }
    if (error <= options.epsilon_tolerance) {
      best = std::move(trial);
      best_error = error;
      break;
    }
    const bool last = trial.epsilon <= kMinEpsilon || round == kMaxTrials;
    if (error < best_error) {
      best_error = error;
      best = last ? std::move(trial) : trial;
    }
    if (last) break;
    // Shrink as if the error were quadratic in eps (as on smooth problems); the next
    // trial checks it.
    const double next = std::max(
        kMinEpsilon, std::min(half.epsilon, RoundDown125(0.7 * trial.epsilon * std::sqrt(options.epsilon_tolerance / error))));
    trial = next == half.epsilon ? std::move(half) : rung(next);
  }
  result->epsilon = best.epsilon;
  result->epsilon_error = best_error;
  --result->epsilon_trials;  // the chosen trial is the ladder's own first rung
  return best;
}

}  // namespace

Positions GeodesicParallelogram(const Topology& topology, const Positions& a, const Positions& b, const Positions& c,
                                const Material& material, const TransportOptions& options,
                                ParallelogramReport* report, ParallelogramPaths* paths,
                                const ParallelogramPaths* guess) {
  material.Validate();
  CheckOptions(topology, options);
  LadderSolvers solvers(topology, material, options);
  return Parallelogram(topology, a, b, c, material, options, &solvers, report, paths, guess);
}

TransportResult Transport(const Topology& topology, const Path& path, const Positions& variation_shape,
                          const Material& material, const TransportOptions& options) {
  const Clock::time_point start = Clock::now();
  if (path.empty()) throw Error("transport: the path has no shape");
  CheckOptions(topology, options);
  for (const Positions& shape : path) CheckShape(topology, shape, "a path shape");
  CheckShape(topology, variation_shape, "the variation shape");
  const int num_rungs = static_cast<int>(path.size()) - 1;
  TransportOptions ladder = options;
  {
    // The tolerance scale of the whole transport (see TransportOptions::interpolation).
    Path linear(options.num_steps + 1);
    for (int k = 0; k <= options.num_steps; ++k)
      linear[k] = Blend(path.front(), path.back(), double(k) / options.num_steps);
    const double scale =
        PathEulerLagrangeResidual(topology, linear, material, options.fixed.mask, options.interpolation.num_threads);
    ladder.interpolation.absolute_tolerance =
        std::max(options.interpolation.absolute_tolerance, options.interpolation.relative_tolerance * scale);
    // The extrapolation steps continue the half geodesic to a K-step path s_A .. s_D,
    // whose EL residual at s_k is K |F|: they end at the geodesics' tolerance too.
    ladder.extrapolation.absolute_tolerance =
        std::max(options.extrapolation.absolute_tolerance, ladder.interpolation.absolute_tolerance / options.num_steps);
  }
  material.Validate();
  // One set of solvers for every rung: structures, orderings and analyses once.
  LadderSolvers solvers(topology, material, ladder);
  TransportResult result;
  result.converged = true;
  FirstRung first;
  if (options.epsilon) {
    result.epsilon = *options.epsilon;
  } else if (num_rungs > 0) {
    first = ChooseEpsilon(topology, path, variation_shape, material, ladder, &solvers, &result);
  }
  const double eps = result.epsilon;
  result.ladder.push_back(path[0] + eps * (variation_shape - path[0]));
  ParallelogramPaths previous;
  for (int n = 0; n < num_rungs; ++n) {
    ParallelogramReport rung;
    ParallelogramPaths paths;
    const bool warm = options.warm_start && n > 0;
    if (n == 0 && first.epsilon > 0.0) {
      result.ladder.push_back(std::move(first.shape));
      rung = std::move(first.report);
      paths = std::move(first.paths);
    } else {
      result.ladder.push_back(Parallelogram(topology, path[n], path[n + 1], result.ladder[n], material, ladder,
                                            &solvers, &rung, &paths, warm ? &previous : nullptr));
    }
    if (options.progress) {
      int extrapolation_iterations = 0;
      for (const ExtrapolationReport& step : rung.extrapolation) extrapolation_iterations += step.iterations;
      char line[240];
      std::snprintf(line, sizeof(line),
                    "rung %d/%d: diagonal %d iterations, half %d, extrapolation %d; W[s_n, s'_n] %.6g; %.2f s%s",
                    n + 1, num_rungs, rung.diagonal.iterations + rung.diagonal.coarse_iterations,
                    rung.half.iterations + rung.half.coarse_iterations, extrapolation_iterations,
                    ElasticEnergy(topology, path[n + 1], result.ladder.back(), material).total, rung.seconds,
                    rung.converged ? "" : " (not converged)");
      options.progress(line);
    }
    if (!rung.converged && result.converged) {
      result.converged = false;
      result.termination = rung.termination;
      result.message = "rung " + std::to_string(n + 1) + " " + rung.message;
    }
    result.rungs.push_back(std::move(rung));
    previous = std::move(paths);
  }
  if (result.converged) result.message = "converged (" + std::to_string(num_rungs) + " rungs)";
  if (result.epsilon_error > options.epsilon_tolerance)
    result.message += "; the automatic epsilon " + internal::Format("%g", result.epsilon) +
                      " misses its target: estimated error of the transported variation " +
                      internal::Format("%.3g", result.epsilon_error) + " > " +
                      internal::Format("%.3g", options.epsilon_tolerance) + " (a given smaller epsilon lowers it where the short geodesics still converge)";
  result.shape = path.back() + (result.ladder.back() - path.back()) / eps;
  result.variation = result.shape - path.back();
  result.seconds = SecondsSince(start);
  return result;
}

CombineResult Combine(const Topology& topology, const Positions& s, const Positions& first, const Positions& second,
                      CombineMethod method, int num_rungs, const Material& material, const TransportOptions& options) {
  if (num_rungs < 1) throw Error("combine: the number of rungs must be >= 1, got " + std::to_string(num_rungs));
  CombineResult result;
  const bool along_first = method != CombineMethod::kFirstAlongSecond;
  const Positions& target = along_first ? first : second;
  const Positions& carried = along_first ? second : first;
  if (method == CombineMethod::kParallelogram) {
    CheckShape(topology, s, "s");
    CheckShape(topology, first, "s'");
    result.base = {s, first};
  } else {
    result.base = Geodesic(topology, s, target, num_rungs, material, options);
  }
  result.transport = Transport(topology, result.base, carried, material, options);
  return result;
}

HolonomyResult Holonomy(const Topology& topology, const std::array<Positions, 3>& vertices,
                        const Positions& variation_shape, int edge_steps, const Material& material,
                        const TransportOptions& options) {
  if (edge_steps < 1) throw Error("holonomy: the edge steps must be >= 1, got " + std::to_string(edge_steps));
  for (const Positions& v : vertices) CheckShape(topology, v, "a triangle vertex");
  CheckShape(topology, variation_shape, "the variation shape");
  HolonomyResult result;
  result.loop.push_back(vertices[0]);
  for (int e = 0; e < 3; ++e) {
    const Path edge = Geodesic(topology, vertices[e], vertices[(e + 1) % 3], edge_steps, material, options);
    result.loop.insert(result.loop.end(), edge.begin() + 1, edge.end());
  }
  result.transport = Transport(topology, result.loop, variation_shape, material, options);
  const Eigen::VectorXd areas = LumpedVertexAreas(topology, vertices[0]);
  result.returned = options.fixed.Any() ? result.transport.shape
                                        : RigidlyAligned(result.transport.shape, variation_shape, areas);
  result.distance = WeightedNorm(result.returned - variation_shape, areas);
  result.variation_norm = WeightedNorm(variation_shape - vertices[0], areas);
  return result;
}

TriangleResult GeodesicTriangle(const Topology& topology, const std::array<Positions, 3>& vertices, int edge_steps,
                                int spoke_steps, const Material& material, const TransportOptions& options) {
  const Clock::time_point start = Clock::now();
  if (edge_steps < 1 || spoke_steps < 1)
    throw Error("triangle: the edge and spoke steps must be >= 1, got " + std::to_string(edge_steps) + " and " +
                std::to_string(spoke_steps));
  material.Validate();
  CheckOptions(topology, options);
  for (const Positions& v : vertices) CheckShape(topology, v, "a triangle vertex");
  TriangleResult result;
  for (int e = 0; e < 3; ++e) {
    result.edges[e] = Geodesic(topology, vertices[e], vertices[(e + 1) % 3], edge_steps, material, options);
    result.edge_lengths[e] = EvaluatePathEnergy(topology, result.edges[e], material).length;
  }
  // The barycenter: one Ceres problem over M and the spokes' inner shapes.
  result.barycenter = (vertices[0] + vertices[1] + vertices[2]) / 3.0;
  for (int i = 0; i < 3; ++i)
    result.spokes[i] = Geodesic(topology, result.barycenter, vertices[i], spoke_steps, material, options);
  ceres::Problem::Options problem_options;
  problem_options.manifold_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  ElasticEnergyOptions energy;
  energy.weight = spoke_steps;
  for (int i = 0; i < 3; ++i) {
    Path& spoke = result.spokes[i];
    for (int k = 1; k <= spoke_steps; ++k) {
      double* undeformed = k == 1 ? result.barycenter.data() : spoke[k - 1].data();
      AddElasticEnergy(&problem, topology, undeformed, spoke[k].data(), material, energy);
    }
    for (int v = 0; v < topology.num_vertices; ++v)
      if (problem.HasParameterBlock(spoke[spoke_steps].data() + 3 * v))
        problem.SetParameterBlockConstant(spoke[spoke_steps].data() + 3 * v);
    for (int k = 1; k < spoke_steps; ++k)
      ApplyVertexDofs(ChooseVertexDofs(topology, spoke[k], options.fixed.mask), spoke[k].data(), &problem);
  }
  ApplyVertexDofs(ChooseVertexDofs(topology, result.barycenter, options.fixed.mask), result.barycenter.data(),
                  &problem);
  ceres::Solver::Options solver;
  solver.minimizer_type = ceres::TRUST_REGION;
  solver.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  solver.initial_trust_region_radius = 1e10;
  solver.max_num_iterations = options.interpolation.max_iterations;
  solver.function_tolerance = 1e-14;
  solver.gradient_tolerance = 1e-14;
  solver.parameter_tolerance = 1e-14;
  solver.num_threads = options.interpolation.num_threads;
  solver.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  internal::SolveCeres(solver, &problem, &summary);
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.termination = result.converged ? Termination::kConverged : internal::CeresTermination(summary);
  result.message = "barycenter: " + summary.BriefReport();
  result.objective = summary.final_cost;
  for (int i = 0; i < 3; ++i) {
    result.spokes[i][0] = result.barycenter;
    result.vertex_distances[i] = EvaluatePathEnergy(topology, result.spokes[i], material).length;
  }
  // Distances from M to the edges' inner nodes against Stewart's flat values.
  for (int e = 0; e < 3; ++e) {
    for (int k = 1; k < edge_steps; ++k) {
      TriangleEdgePoint point;
      point.edge = e;
      point.t = double(k) / edge_steps;
      const Path spoke = Geodesic(topology, result.barycenter, result.edges[e][k], spoke_steps, material, options);
      point.distance = EvaluatePathEnergy(topology, spoke, material).length;
      const double d0 = result.vertex_distances[e], d1 = result.vertex_distances[(e + 1) % 3];
      const double l = result.edge_lengths[e], t = point.t;
      point.flat = std::sqrt(std::max(0.0, (1 - t) * d0 * d0 + t * d1 * d1 - t * (1 - t) * l * l));
      result.points.push_back(point);
    }
  }
  result.seconds = SecondsSince(start);
  return result;
}

}  // namespace shellspace
