// shellspace/extrapolation.h
//
// Discrete geodesic extrapolation (the discrete exponential map), shooting, and the
// discrete logarithm (paper section 4; conventions docs/energies.md; how the solvers
// work and why: docs/solvers.md).
//
// One extrapolation step: given s_{k-1} and s_k, find s_{k+1} with
//     F(s_{k+1}) = d2 W[s_{k-1}, s_k] + d1 W[s_k, s_{k+1}] = 0,
// the Euler-Lagrange equation of the discrete path energy at s_k (d_i: derivative with
// respect to the i-th argument). F has 3 components per vertex (vertex-major; units of
// energy per length, mu * length for the membrane). Its Jacobian with respect to
// s_{k+1} is the mixed second derivative of W[s_k, s_{k+1}],
//     M_ab = dF_a / d(s_{k+1})_b = d^2 W[s_k, s_{k+1}] / (d(s_k)_a d(s_{k+1})_b)
// (rows: undeformed s_k, columns: deformed s_{k+1}; reference.h's hess_mixed, not its
// transpose; not symmetric). F comes from the Ceres functors' code (membrane_cost.h,
// bending_cost.h) by automatic differentiation; M, which only steers Newton's steps, by
// default from the hand-derived reference (as interpolation's Hessian), optionally from
// the functors' nested Jets; never by finite differences.
//
// F is invariant under rigid motions of s_{k+1}: each step removes that gauge exactly
// (gauge.h, chosen on the predictor s_k + (s_k - s_{k-1})). Fixed vertices (a mask)
// of s_{k+1} have no equation (their F is a reaction force) and are placed by
// FixedMotion. The solve starts at the predictor s_k + beta (s_k - s_{k-1}), beta = 1
// halved while the predictor has a degenerate triangle, and never returns non-finite
// positions: a solve that cannot proceed returns its last finite iterate, unconverged.
//
// Stopping: the residual |F|_inf over the coordinates of the non-fixed vertices must
// fall to max(relative_tolerance * |F(predictor)|_inf, absolute_tolerance, rounding
// floor), where the floor 2 eps max_a sum_b |M_ab| |(s_{k+1})_b| is the change of F
// when s_{k+1} is rounded to double (large on meshes with large coordinates and
// slivers, where a relative 1e-12 is never reached; Newton then ends at the floor).
//
// Three solvers reach the same root:
//  - kQuasiNewton (default, the fastest): on the diagonal s_{k+1} = s_k, M is minus
//    the rest Hessian G_k = Hess_2 W[s_k, .] (RestHessian below), which is symmetric
//    positive definite once the gauge is removed. One sparse Cholesky of G_k, then
//    Anderson-accelerated chord steps, each one values-only evaluation of F and one
//    pair of triangular solves. Where it stops improving (a step too large for
//    chord steps), Newton's method takes over from its best iterate with GMRES
//    preconditioned by the same Cholesky (Newton-Krylov: a Jacobian evaluation per
//    iteration, no new factorization). It hands over to kNewtonLU
//    (ExtrapolationReport::fallback says why) if the Cholesky fails, a step stays
//    degenerate, or Newton-Krylov does not converge either.
//  - kNewtonLU: Newton's method on the gauge-reduced square system with the Jacobian
//    M (jacobian_source), factorized by UMFPACK's sparse LU, with an Armijo line search on
//    1/2 |F|^2; quadratic convergence.
//  - kCeresLeastSquares: ceres::Solve of the least-squares problem whose residuals are
//    F's components; Ceres' normal equations square M's condition number, so it is the
//    slowest and may stall on ill-conditioned meshes.
// Cost per step: the rest data and constant term of s_k (one pass over the faces and
// hinges), a sparse factorization of a 3m x 3m matrix with the mesh's 2-ring pattern
// (quasi-Newton: once; LU: per iteration), and per iteration one pass over the
// elements.
#ifndef SHELLSPACE_EXTRAPOLATION_H_
#define SHELLSPACE_EXTRAPOLATION_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "shellspace/elastic_energy.h"
#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/path_energy.h"
#include "shellspace/termination.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

enum class ExtrapolationSolver { kQuasiNewton, kNewtonLU, kCeresLeastSquares };

struct ExtrapolationOptions {
  ExtrapolationSolver solver = ExtrapolationSolver::kQuasiNewton;
  // The fixed vertices of s_{k+1} (fixed_vertices.h): no equation, placed by
  // fixed.motion, by default kHold (they keep their positions in s_k, so in shooting
  // they stay where s_1 has them), unlike InterpolationOptions::fixed's kLinear.
  FixedVertices fixed{{}, FixedMotion::kHold};
  double relative_tolerance = 1e-12;
  double absolute_tolerance = 0.0;
  // Where Newton's Jacobian M comes from (F always comes from the functors' Jets):
  // the hand-derived reference's element Hessians (reference.h), several times cheaper,
  // or the functors' nested Jets (kAutodiff). Both agree to rounding, so the root is
  // the same; only the Newton steps' cost differs. The quasi-Newton iteration's metric
  // always comes from the functors' first-order Jets.
  HessianSource jacobian_source = HessianSource::kHandDerived;
  // Newton (or Ceres) iterations per step, each one linear solve.
  int max_iterations = 20;
  // kQuasiNewton: its iterations (one values-only evaluation and one pair of
  // triangular solves each, a small fraction of a Newton iteration) before it hands
  // over to Newton (which then has max_iterations of its own).
  int max_quasi_newton_iterations = 50;
  // kNewtonLU only: keep the LU factorization of an earlier iterate's Jacobian (chord
  // steps: no new Jacobian, no new LU, one values-only evaluation and one solve per
  // iteration) as long as that is predicted to be cheaper than refactorizing, i.e.
  // unless the remaining chord iterations at the last contraction rate would exceed
  // ~20 (the cost of a Jacobian and an LU), a step contracts by less than 0.9, or a
  // step needs the line search. Converges linearly instead of quadratically, with
  // more (cheap) iterations and far fewer factorizations.
  bool reuse_factorization = false;
  // kQuasiNewton: the fill-reducing ordering of its Cholesky, computed on the vertex
  // graph (each vertex's DOFs kept together) once per shot path, then rearranged into
  // a postorder of its elimination tree; the metric is assembled straight into that
  // order, lower triangle only, which CHOLMOD factorizes as it stands (no permuted
  // copies of the matrix at the analysis or per factorization). kMetis: METIS nested
  // dissection (fewer factorization flops than AMD on large meshes, but several times
  // as long to compute); kAmd: AMD; kNestedDissection: CHOLMOD's constrained nested
  // dissection. kAutomatic: AMD for a single ExtrapolateStep (one factorization),
  // METIS for Shoot and Exponential (its ordering serves every step).
  FillOrdering ordering = FillOrdering::kAutomatic;
  // Threads for the element evaluation and for Ceres (default: DefaultNumThreads). With
  // more than one, OpenBLAS is held at one thread during a step, as for interpolation
  // (InterpolationOptions).
  int num_threads = DefaultNumThreads();
  // Multiresolution (docs/solvers.md): the number of mesh levels, as
  // InterpolationOptions::levels (1: the input mesh alone). With L > 1 an Extrapolator
  // builds the mesh hierarchy (BuildMeshHierarchy with L levels) of the pair of its
  // first step (Shoot, Exponential: s_0 and s_1) and keeps it, with one coarse
  // Extrapolator per level, for its later steps. Each step restricts s_{k-1} and s_k
  // to every level (so the coarse problems are the fine one's, not an independent
  // coarse path), solves the coarsest step from its predictor and each finer one from
  // its own linear predictor 2 s_k - s_{k-1} plus the coarser level's correction of the
  // coarser predictor, extended to it (multires/prolongation.h; the predictor carries
  // the fine detail), coarse levels to a relative tolerance of 1e-6 (or the requested
  // one where looser). The input level's step starts there, moved rigidly onto the
  // predictor's gauge, if its |F|_inf is below the predictor's, else from the predictor
  // (ExtrapolationReport::start_fallback says why); its stopping rule is the
  // single-level one (relative to |F(predictor)|_inf), so the result is the fine step's
  // root to the same tolerance. kAutomaticLevels is 1 on every mesh: a good start
  // saves the chord iteration only a few of its iterations (each cuts the residual by
  // a roughly constant factor, whatever the start), fewer than the coarse steps cost
  // (docs/solvers.md, "Multiresolution steps").
  int levels = InterpolationOptions::kAutomaticLevels;
  // Shooting only: called once per extrapolation step with a one-line message
  // (nullptr: silent).
  std::function<void(const std::string&)> progress;
};

// How one extrapolation step went.
struct ExtrapolationReport {
  bool converged = false;
  Termination termination = Termination::kConverged;  // why the solve stopped
  std::string message;          // the same in words
  int iterations = 0;           // linear solves (Newton or Ceres iterations)
  double predictor_scale = 1.0; // beta of the predictor s_k + beta (s_k - s_{k-1})
  double initial_residual = 0.0;  // |F|_inf at the predictor
  double residual = 0.0;          // |F|_inf at the returned shape
  double tolerance = 0.0;         // the stopping threshold used
  double rounding_floor = 0.0;    // estimated rounding level of F (see the top)
  // |F|_inf at the predictor, then after every accepted step.
  std::vector<double> residual_history;
  int line_search_backtracks = 0;  // step halvings (LU) or rejected steps (Ceres)
  int factorizations = 0;          // sparse factorizations (Cholesky or LU)
  int krylov_iterations = 0;       // GMRES iterations of the Newton-Krylov stage
  // kQuasiNewton: why it handed over to Newton-Krylov and, if that did not converge
  // either, why it handed over to Newton-LU (empty if the chord iteration converged).
  std::string fallback;
  // Wall time: total; element derivatives, i.e. evaluation and gathering of F and M
  // (including the step's setup: the constant term and the rest data of s_k); linear
  // solves (LU: reduced assembly, symbolic analysis, factorizations and solves; Ceres:
  // its linear solver time).
  double seconds = 0.0;
  double seconds_derivatives = 0.0;
  double seconds_linear_solves = 0.0;
  // Multiresolution: one entry per level, levels[0] the input mesh's step (the rest
  // coarser, as in MeshHierarchy; a coarse level not reached, after a coarser one
  // failed, has no iterations and converged false); a single-level step has none. The
  // fields above are the input level's step.
  struct Level {
    int vertices = 0;
    int iterations = 0;
    double residual = 0.0;   // |F|_inf at the level's root
    double tolerance = 0.0;
    bool converged = false;
    double seconds = 0.0;    // the level's restriction, prolongation and solve
  };
  std::vector<Level> levels;
  // Multiresolution: whether the input level's step started from the prolonged coarse
  // root, and if not why (a coarse step failed or threw, the prolonged start's |F|_inf
  // was not below the predictor's, or BuildMeshHierarchy threw: then every step is a
  // single-level one and says so here).
  bool prolonged_start = false;
  std::string start_fallback;
  double start_residual = 0.0;  // |F|_inf where the solve started
  double seconds_hierarchy = 0.0;  // building the hierarchy (the first step only)
};

// s_{k+1} from s_{k-1} = `previous` and s_k = `current`. Throws shellspace::Error for
// inconsistent sizes, non-finite input, an invalid material, a mask of the wrong
// size, a degenerate triangle in `previous` or `current`, or a mesh component too
// degenerate for a gauge; a solve that does not converge returns its last (finite)
// iterate with report->converged false.
Positions ExtrapolateStep(const Topology& topology, const Positions& previous, const Positions& current,
                          const Material& material, const ExtrapolationOptions& options = ExtrapolationOptions(),
                          ExtrapolationReport* report = nullptr);

// Consecutive extrapolation steps on one mesh with one material and one set of options
// (a shot path, the steps of a transport): the system structure, the fill-reducing
// ordering and the symbolic analysis of the quasi-Newton's Cholesky are built once and
// kept (the analysis while the DOF pattern stays the same). With FillOrdering::
// kAutomatic the ordering is METIS's (fewer factorization flops than AMD, computed
// once). Step(previous, current) is ExtrapolateStep(topology,
// previous, current, material, options); it throws and reports as ExtrapolateStep.
// The topology must outlive the Extrapolator. Not thread-safe.
class Extrapolator {
 public:
  Extrapolator(const Topology& topology, const Material& material,
               const ExtrapolationOptions& options = ExtrapolationOptions());
  ~Extrapolator();
  Extrapolator(const Extrapolator&) = delete;
  Extrapolator& operator=(const Extrapolator&) = delete;

  Positions Step(const Positions& previous, const Positions& current, ExtrapolationReport* report = nullptr);

  const ExtrapolationOptions& options() const;
  // What a step models (with fixed vertices only the elements touching a free vertex;
  // model_reduction.h) and what the full model would have, for one step.
  ModelSize modelled() const;
  ModelSize full() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// One step of a shot path: the shape it produced and W[s_{k-1}, s_k] (membrane and
// weighted bending, from ElasticEnergy).
struct ShootingStep {
  int shape = 0;          // k: this step computed s_k and ends at it
  EnergySplit energy;     // W[s_{k-1}, s_k]
  ExtrapolationReport solve;
};

struct ShootingReport {
  bool converged = false;  // every step converged
  Termination termination = Termination::kConverged;  // the failed step's, or kConverged
  std::string message;
  EnergySplit initial_energy;       // W[s_0, s_1] (the given first step)
  // What the steps modelled (with fixed vertices: only the elements that touch a free
  // vertex, and the vertices they read; variables before the gauge), next to the full
  // model (every vertex and element).
  ModelSize modelled, full;
  std::vector<ShootingStep> steps;  // one per extrapolation step, s_2 onwards
  double seconds = 0.0;
};

// Shoots `num_steps` >= 1 extrapolation steps from the pair (s0, s1): returns s_0, s_1
// (unchanged) and s_2 .. s_{num_steps + 1}. Stops early at the first step that does
// not converge, with report->converged false: that step is in report->steps, its
// shape is not returned. Errors as ExtrapolateStep.
Path Shoot(const Topology& topology, const Positions& s0, const Positions& s1, int num_steps,
           const Material& material, const ExtrapolationOptions& options = ExtrapolationOptions(),
           ShootingReport* report = nullptr);

// The discrete exponential map Exp_{s0}(v) with K = num_steps >= 1 steps:
// s_1 = s0 + v / K, then K - 1 extrapolation steps; returns s_0 .. s_K (s_K is the
// value of the map). `velocity` is m x 3 like a shape (units of length).
Path Exponential(const Topology& topology, const Positions& s0, const Positions& velocity, int num_steps,
                 const Material& material, const ExtrapolationOptions& options = ExtrapolationOptions(),
                 ShootingReport* report = nullptr);

// The discrete logarithm Log_{a}(b) = K (s_1 - s_0) of the discrete geodesic
// s_0 = a, ..., s_K = b computed by Interpolate with K = num_steps >= 1 steps, so that
// Exponential(a, Log_a(b), K) returns b up to the solvers' tolerances and a rigid
// motion, which need not be small: interpolation places its inner shapes near the
// linear blend, extrapolation near its predictor, and Exp continues the rigid part of
// s_1's placement, which can add up to tenths of a radian at s_K.
// If `path` is given it receives the geodesic. Errors and convergence as Interpolate
// (check report->converged).
Positions Logarithm(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                    const Material& material, const InterpolationOptions& options = InterpolationOptions(),
                    InterpolationReport* report = nullptr, Path* path = nullptr);

// F(next) and its Jacobian dF/d(next) for s_{k-1} = previous, s_k = current,
// s_{k+1} = next, with the same element code the solvers use: 3m entries and a
// 3m x 3m matrix (3 x 3 blocks for every pair of vertices that share a triangle or a
// hinge), all vertices included. The Jacobian is left empty unless `jacobian`; it
// comes from `source` (ExtrapolationOptions::jacobian_source). Throws
// shellspace::Error for bad sizes or if `next` has a degenerate triangle.
struct ExtrapolationSystem {
  Eigen::VectorXd residual;
  Eigen::SparseMatrix<double> jacobian;
};
ExtrapolationSystem EvaluateExtrapolationSystem(const Topology& topology, const Positions& previous,
                                                const Positions& current, const Positions& next,
                                                const Material& material, bool jacobian = true,
                                                HessianSource source = HessianSource::kHandDerived);

}  // namespace shellspace

#endif  // SHELLSPACE_EXTRAPOLATION_H_
