// shellspace/extrapolation.h
//
// Discrete geodesic extrapolation (the discrete exponential map), shooting, and the
// discrete logarithm (paper section 4; conventions docs/energies.md).
//
// One extrapolation step: given s_{k-1} and s_k, find s_{k+1} with
//     F(s_{k+1}) = d2 W[s_{k-1}, s_k] + d1 W[s_k, s_{k+1}] = 0,
// the Euler-Lagrange equation of the discrete path energy at s_k (d_i: derivative with
// respect to the i-th argument). F has 3 components per vertex (vertex-major; units of
// energy per length, mu * length for the membrane). Its Jacobian with respect to
// s_{k+1} is the mixed second derivative of W[s_k, s_{k+1}],
//     M_ab = dF_a / d(s_{k+1})_b = d^2 W[s_k, s_{k+1}] / (d(s_k)_a d(s_{k+1})_b)
// (rows: undeformed s_k, columns: deformed s_{k+1}; reference.h's hess_mixed, not its
// transpose; not symmetric). Everything comes from the Ceres functors' code
// (membrane_cost.h, bending_cost.h) by automatic differentiation, never by finite
// differences: the constant first term once per step with first-order Jets over s_k
// (as the deformed shape), the second term and M with nested Jets, inner over the
// undeformed vertices (s_k), outer over the deformed ones (s_{k+1}). W is translation
// invariant in each argument, so every element holds one vertex of each shape constant
// and recovers that vertex's derivatives as minus the sum of the others' (Jets of
// 6 x 6 per triangle and 9 x 9 per hinge instead of 9 x 9 and 12 x 12). Each element
// is evaluated once per point; F and M's 3 x 3 blocks are gathered from the results.
//
// Gauge. F(s_{k+1}) is invariant under rigid motions of s_{k+1}, so the step removes
// that gauge exactly with gauge.h: VertexDofs chosen on the predictor
// s_k + (s_k - s_{k-1}) (per connected component: A held at its predictor position, B
// on the predictor's line AB, C in its plane ABC; where vertices are fixed, they take
// A's and B's place). Fixed vertices (a mask) of s_{k+1} keep their positions in s_k
// and have no equation (their F is a reaction force). F is orthogonal to the
// infinitesimal rigid motions of s_k (translations, rotations w x (s_k)_a), for every
// s_{k+1}: W[s, s~] is invariant under rigid motions of its undeformed argument s and
// d1 W is the derivative in s. (Not of s_{k+1}: F is orthogonal to the rotations
// w x (s_{k+1})_a only at s_{k+1} = s_k.) So the 6 components per mesh component that
// the gauge drops are implied by the others as long as the dropped directions are
// independent on s_k's rigid motions, which the step checks.
//
// Three solvers over the same F, gauge and root:
//  - kQuasiNewton (default, the fastest): Anderson-accelerated quasi-Newton on the
//    linear model M ~ M(s_k) = -G_k. On the diagonal s_{k+1} = s_k the mixed Hessian
//    is minus G_k = Hess_2 W[s_k, .] at s_k (RestHessian, metric.h, twice the metric; d1 W and d2 W vanish there, so
//    d1 d2 W = -d2 d2 W), which first-order Jets give exactly as J^T J of the
//    functors' residuals (they vanish at rest). P^T G_k P is symmetric positive
//    definite: one CHOLMOD supernodal Cholesky (about a fifth of an LU's time), then per
//    iteration one values-only evaluation of F and one pair of triangular solves,
//    mixed with the last 5 steps (Anderson type II). Converges linearly-to-
//    superlinearly in ~10-15 cheap iterations where Newton needs 4 expensive ones
//    (Jacobian by nested Jets + LU each). It hands over to kNewtonLU (from its best
//    iterate; ExtrapolationReport::fallback says why) if the gauge triangle is
//    rotated (see below), the Cholesky fails, a step stays degenerate after 10
//    halvings, or it stops improving its best residual by 10% for 4 iterations.
//  - kNewtonLU: Newton's method on the square reduced system
//    P^T F(x0 + P z) = 0 (P the DOF basis, x = x0 + sum_v basis_v z_v), reduced
//    Jacobian P^T M P, structurally symmetric, factorized by UMFPACK (sparse LU,
//    METIS ordering, symbolic analysis once per step). P^T F = 0 is equivalent to
//    F = 0 by the orthogonality above unless the gauge triangle of the predictor is
//    rotated by ~90 degrees against s_k's (never for the predictor of a rigid motion,
//    at most 30 degrees); then the DOF basis chosen on s_k gives the equations
//    instead. An Armijo backtracking line search on 1/2 |F|^2 shortens steps that do
//    not decrease it or that produce a degenerate triangle (the membrane barrier).
//    Optionally the factorization is kept over iterations (reuse_factorization).
//  - kCeresLeastSquares (the canonical formulation): ceres::Solve of the least-squares
//    problem whose residuals are F's 3 components per non-fixed vertex (gauge vertices
//    included) over the parameter blocks of s_{k+1} (3 doubles per vertex, in the
//    caller's memory), the gauge applied by ApplyVertexDofs (A and fixed vertices
//    constant, B and C SubspaceManifolds). Levenberg-Marquardt from a trust radius of
//    1e16, i.e. Gauss-Newton, which is Newton here since the residual vanishes at the
//    root. An EvaluationCallback evaluates all elements once per point; the per-vertex
//    CostFunctions copy from it. Ceres factorizes the normal equations
//    (MP)^T (MP) (CHOLMOD): their condition number is the square of M's and their
//    sparsity the 4-ring of the mesh instead of M's 2-ring. On well-conditioned
//    problems it converges like kNewtonLU; on the faces of ../shared/data (cond(P^T M P)
//    ~2.5e10 free, ~1e8 with the boundary fixed) the squared condition number makes its
//    steps inexact (linear convergence; free, it stalls near 1e-7 of the initial
//    residual) and each iteration costs ~2-4x an LU iteration.
//
// Predictor and barrier: the solve starts at s_k + beta (s_k - s_{k-1}) with beta = 1,
// halved (20 times at most, then s_k) while F is not finite there (a degenerate
// triangle). A step never returns non-finite positions: a solve that cannot proceed
// stops with report->converged false and its last finite iterate.
//
// Stopping: the residual is |F|_inf over the coordinates of the non-fixed vertices
// (all 3, gauge vertices included); a solve has converged when it is at most
//     tolerance = max(relative_tolerance * |F(predictor)|_inf, absolute_tolerance,
//                     rounding floor),
// defaults 1e-12 and 0. The rounding floor, 2 eps max_a sum_b |M_ab| |(s_{k+1})_b|
// (per row, at the first Jacobian), is the change of F when s_{k+1} is rounded to
// double, below which F cannot be resolved: on unit-size meshes ~1e-15, but ~1e-10 on
// the faces (coordinates ~1e3, slivers with |M| ~ 1e2), where 1e-12 relative would
// never be reached. With the defaults Newton typically ends at the floor.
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
  // Newton (or Ceres) iterations per step, each one linear solve.
  int max_iterations = 20;
  // kQuasiNewton: its iterations (one values-only evaluation and one pair of
  // triangular solves each, ~1/10 of a Newton iteration on the faces) before it hands
  // over to Newton (which then has max_iterations of its own).
  int max_quasi_newton_iterations = 50;
  // kNewtonLU only: keep the LU factorization of an earlier iterate's Jacobian (chord
  // steps: no new Jacobian, no new LU, one values-only evaluation and one solve per
  // iteration) as long as that is predicted to be cheaper than refactorizing, i.e.
  // unless the remaining chord iterations at the last contraction rate would exceed
  // ~20 (the cost of a Jacobian and an LU), a step contracts by less than 0.9, or a
  // step needs the line search. Converges linearly instead of quadratically, with
  // more (cheap) iterations and far fewer factorizations (faces: 1 instead of 4).
  bool reuse_factorization = false;
  // kQuasiNewton: the fill-reducing ordering of its Cholesky, computed on the vertex
  // graph (each vertex's DOFs kept together) once per shot path, then rearranged into
  // a postorder of its elimination tree; the metric is assembled straight into that
  // order, lower triangle only, which CHOLMOD factorizes as it stands (no permuted
  // copies of the matrix at the analysis or per factorization). kMetis: METIS nested
  // dissection (faces: 22% fewer factorization flops than AMD, but 41-62 ms to compute
  // against 4-12 ms, loaded machine); kAmd: AMD; kNestedDissection: CHOLMOD's
  // constrained nested dissection.
  // kAutomatic: AMD for a single ExtrapolateStep, METIS for Shoot and Exponential.
  FillOrdering ordering = FillOrdering::kAutomatic;
  // Threads for the element evaluation and for Ceres (default: DefaultNumThreads). With
  // more than one, OpenBLAS is held at one thread during a step, as for interpolation
  // (InterpolationOptions).
  int num_threads = DefaultNumThreads();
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
  // kQuasiNewton: why it handed over to Newton (empty if it did not).
  std::string fallback;
  // Wall time: total; element derivatives, i.e. evaluation and gathering of F and M
  // (including the step's setup: the constant term and the rest data of s_k); linear
  // solves (LU: reduced assembly, symbolic analysis, factorizations and solves; Ceres:
  // its linear solver time).
  double seconds = 0.0;
  double seconds_derivatives = 0.0;
  double seconds_linear_solves = 0.0;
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
// kAutomatic the ordering is METIS's (22% fewer factorization flops than AMD on the
// faces, computed once). Step(previous, current) is ExtrapolateStep(topology,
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
// s_1's placement (hexagon to bump, K = 4: 0.5 rad at s_K; congruent to b to 1e-14).
// If `path` is given it receives the geodesic. Errors and convergence as Interpolate
// (check report->converged).
Positions Logarithm(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                    const Material& material, const InterpolationOptions& options = InterpolationOptions(),
                    InterpolationReport* report = nullptr, Path* path = nullptr);

// F(next) and its Jacobian dF/d(next) for s_{k-1} = previous, s_k = current,
// s_{k+1} = next, with the same element code the solvers use: 3m entries and a
// 3m x 3m matrix (3 x 3 blocks for every pair of vertices that share a triangle or a
// hinge), all vertices included. The Jacobian is left empty unless `jacobian`. Throws
// shellspace::Error for bad sizes or if `next` has a degenerate triangle.
struct ExtrapolationSystem {
  Eigen::VectorXd residual;
  Eigen::SparseMatrix<double> jacobian;
};
ExtrapolationSystem EvaluateExtrapolationSystem(const Topology& topology, const Positions& previous,
                                                const Positions& current, const Positions& next,
                                                const Material& material, bool jacobian = true);

}  // namespace shellspace

#endif  // SHELLSPACE_EXTRAPOLATION_H_
