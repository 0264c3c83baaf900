// shellspace/interpolation.h
//
// Discrete geodesic interpolation: the path s_0 = A, s_1, ..., s_K = B that minimizes
// the path energy E = K sum_k W[s_{k-1}, s_k] over the inner shapes s_1..s_{K-1}
// (paper section 4; conventions docs/energies.md; how the solvers work:
// docs/solvers.md).
//
// Two solvers minimize the same energy:
//  - kNewton (default): shellspace's exact Newton method on the true Hessian of E
//    (membrane stress terms included, unlike Gauss-Newton), by default by conjugate
//    gradients preconditioned with CHOLMOD factors of its diagonal blocks. Where the
//    Hessian is not positive definite the Gauss-Newton matrix J^T J gives the
//    direction, and an Armijo line search on E keeps every step a descent that
//    respects the membrane barrier. By default the K/2-step geodesic seeds the K-step
//    one (coarse to fine), soft shells start from a continuation in eta,
//    bending-dominated ones from elastic averages of A and B, and shapes turned far
//    against each other from the rigid blend of their triangles (InitialPath).
//  - kCeresTrustRegion: ceres::Solve on the path-energy problem of path_energy.h
//    (Levenberg-Marquardt or dogleg over Gauss-Newton, SPARSE_NORMAL_CHOLESKY on
//    SuiteSparse).
// The rigid-motion gauge of every inner shape is removed exactly (gauge.h) in both.
// Cost per Newton iteration: one pass over the K (faces + hinges) elements for the
// gradient and Hessian (3m (K - 1) unknowns, 2-ring blocks), K - 1 sparse block
// factorizations (not at every iteration: they are reused while they precondition
// well) and a few CG iterations; typically a handful of iterations per solve.
//
// Convergence is judged by the Euler-Lagrange residual: the max-norm of the gradient
// of E with respect to the coordinates of the non-fixed vertices of the inner shapes,
// computed with the hand-derived reference (PathEulerLagrangeResidual). A solve stops
// when it is at most
//     max(relative_tolerance * EL(linear blend of A and B), absolute_tolerance)
// (the linear blend gives a scale of the problem that does not depend on how good the
// initial path is; the rigid blend where the linear one nearly collapses a triangle,
// kDegenerateBlendAreaRatio); Newton also stops at the rounding floor of the gradient, the
// larger of 1e3 eps times the largest sum of absolute element contributions to one
// gradient entry and 2 eps max_i sum_j |H_ij| |x_j| (the gradient's change when the
// unknowns are rounded; it dominates for stiff bending and tiny deformations).
// Where the Hessian is indefinite, Newton takes its direction from the Gauss-Newton
// matrix: with kBlockPcg (any K) as the preconditioner of CG on the true Hessian,
// truncated at negative curvature; with kCholesky by solving with it. With kBlockPcg,
// where the residual already falls a hundredfold per step and that rate predicts the
// tolerance (margin 2), the last step is a chord step on the previous iterate's
// Hessian; the residual at the new iterate decides convergence as always.
#ifndef SHELLSPACE_INTERPOLATION_H_
#define SHELLSPACE_INTERPOLATION_H_

#include <functional>
#include <string>
#include <vector>

#include "shellspace/elastic_energy.h"
#include "shellspace/fixed_vertices.h"
#include "shellspace/material.h"
#include "shellspace/path_energy.h"
#include "shellspace/termination.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

enum class InterpolationSolver { kNewton, kCeresTrustRegion };

// Newton: the source of the exact Hessian. Both are exact and agree to rounding (see
// the tests); the hand-derived one is more than an order of magnitude cheaper than
// nested Jets (docs/performance.md).
enum class HessianSource { kHandDerived, kAutodiff };

// Newton: how H d = -g is solved. kCholesky factorizes the whole Hessian (CHOLMOD
// supernodal). kBlockPcg runs conjugate gradients preconditioned by the Cholesky
// factors of the Hessian's diagonal blocks, one per inner shape, to a relative
// residual that shrinks with the gradient (inexact Newton), truncated at negative
// curvature. For K >= 3 the joint factorization couples the 3 coordinates of every
// vertex in K - 1 shapes and fills in far more than the blocks (on the faces with
// K = 4, about six times the flops of the three blocks together), so kBlockPcg is the
// default. Its block factors are kept over iterations while they precondition well
// (until the CG work done with them exceeds a factorization's, and only where a
// factorization costs >= 8 CG iterations), CG with old factors tightened to the
// Eisenstat-Walker forcing; a solve from a good start then factorizes once.
// For K = 2 (one block) both solve H d = -g exactly where H is positive definite
// (up to the forcing, with old factors); where it is not, kBlockPcg runs CG on H
// preconditioned by the Gauss-Newton factorization, which keeps H's positive
// curvature, and kCholesky takes the Gauss-Newton step, which can stall at very small
// bending weights. Details: docs/solvers.md.
enum class NewtonLinearSolver { kCholesky, kBlockPcg };

// The fill-reducing ordering of the sparse Cholesky factorizations (CHOLMOD).
enum class FillOrdering {
  kAutomatic,         // CHOLMOD's choice (AMD, and METIS where AMD fills too much)
  kAmd,               // approximate minimum degree
  kMetis,             // METIS nested dissection
  kNestedDissection,  // CHOLMOD's nested dissection (METIS-based, constrained)
};
// kCeresTrustRegion: the trust-region strategy and the linear solver of ceres::Solve
// (the study docs/study/study.md compares them). The normal equations J^T J are
// factorized by CHOLMOD (SuiteSparse) or Eigen's SimplicialLDLT (EIGEN_SPARSE), or
// solved by conjugate gradients on them (CGNR, Jacobi preconditioner).
enum class CeresStrategy { kLevenbergMarquardt, kDogleg };
enum class CeresLinearSolver { kSuiteSparseCholesky, kEigenSparseCholesky, kCgnr };

enum class InitialPath {
  // s_k = (1 - k/K) A + k/K B; where that shrinks a triangle to below
  // kCollapsedBlendAreaRatio of its area in A and B (LinearBlendAreaRatio: shapes
  // turned far against each other, a plate rolled up, a cylinder twisted by 2 pi),
  // kRigidBlend instead.
  kLinear,
  kPaperScheme,  // A, ..., A, B, then Gauss-Seidel sweeps over odd and even shapes
  // s_k = argmin_s (1 - k/K) W[A, s] + k/K W[B, s] (mean.h, ElasticAverage), each from
  // s_{k-1}: between isometric shapes the path of linearly blended dihedral angles at
  // the edge lengths of A, far closer to a bending-dominated geodesic than the linear
  // blend, which compresses the shell where A and B are bent apart. Where the linear
  // blend collapses (kLinear), each average starts from the rigid blend's s_k. Chosen
  // automatically for rho > 10 (see continuation_levels).
  kElasticAverages,
  // Each triangle's rotation and stretch blended from A to B and the vertices fitted
  // to them (rigid_blend.h, RigidBlendPath): no collapse where A and B are turned
  // against each other, turns beyond pi included.
  kRigidBlend,
};

// InitialPath::kLinear: the smallest area ratio of the linear blend's triangles below
// which it starts from the rigid blend.
constexpr double kCollapsedBlendAreaRatio = 0.1;
// Below this ratio the rigid blend also replaces the linear blend as the scale of the
// relative tolerance (the linear blend's residual then measures the membrane barrier).
constexpr double kDegenerateBlendAreaRatio = 1e-3;

struct InterpolationOptions {
  InterpolationSolver solver = InterpolationSolver::kNewton;
  HessianSource hessian = HessianSource::kHandDerived;
  NewtonLinearSolver linear_solver = NewtonLinearSolver::kBlockPcg;
  FillOrdering ordering = FillOrdering::kAutomatic;
  InitialPath initial_path = InitialPath::kLinear;
  CeresStrategy ceres_strategy = CeresStrategy::kLevenbergMarquardt;
  CeresLinearSolver ceres_linear_solver = CeresLinearSolver::kSuiteSparseCholesky;
  // A starting path of K + 1 shapes (a warm start from a related geodesic) used
  // instead of initial_path, coarse to fine and continuation; its end shapes are
  // replaced by A and B, its fixed vertices by their linear blend. Empty: none.
  Path initial_guess;
  // Coarse to fine in K: for even K >= 4, first solve with K / 2 steps (recursively),
  // insert each midpoint as the geodesic midpoint (K = 2 solve) of its neighbours,
  // then solve with K. The K-step Hessian couples all inner shapes, so its
  // factorization costs far more per iteration than the coarser and the local solves.
  bool coarse_to_fine = true;
  // Multiresolution (docs/solvers.md): with L > 1 levels, the mesh hierarchy of A and
  // B (mesh_hierarchy.h, BuildMeshHierarchy with L levels) is built, the geodesic is
  // solved on the coarsest level (with coarse to fine in K and continuation as usual),
  // prolonged to the next finer level with the fine end shapes' detail (each inner
  // shape from its coarse one) and solved there from it, up to the input mesh, whose
  // solve has the same stopping rule as a single-level solve (the result is the fine
  // problem's). Coarse levels are solved to a relative tolerance of 1e-6 (or the
  // requested one where that is looser). Cost: the input level's solve from the
  // prolonged path, plus the coarse levels' (about a quarter each).
  // 1: the input mesh alone. kAutomaticLevels chooses from the vertex count
  // (AutomaticLevels): 1 below kMultiresolutionMinVertices, so small meshes solve as
  // before. Not used with an initial_guess.
  static constexpr int kAutomaticLevels = -1;
  static constexpr int kMultiresolutionMinVertices = 20000;
  int levels = kAutomaticLevels;
  // Continuation in the bending weight: solve first with eta * factor^n, ...,
  // eta * factor, each solve starting from the previous geodesic (n = 0: off).
  // kAutomaticContinuation chooses from the dimensionless stiffness ratio
  // rho = eta / (mean edge length of A)^2: for rho > 10 (bending-dominated, where
  // Newton from the linear blend crawls through a strongly non-convex landscape) the
  // coarsest level starts from kElasticAverages instead of the linear blend (where
  // initial_path is kLinear) and there is no continuation; for rho < 1e-3 (a
  // compressed membrane with little bending stiffness is indefinite) from a stiffer
  // one, factor 10, until rho >= 1e-3; at most 4 levels; otherwise none.
  static constexpr int kAutomaticContinuation = -1;
  int continuation_levels = kAutomaticContinuation;
  double continuation_factor = 10.0;
  // The fixed vertices (fixed_vertices.h): every inner shape has them at their linear
  // blend of A and B (motion kLinear, the only one interpolation has). At least one
  // vertex must be free.
  FixedVertices fixed;
  // Model only what the fixed vertices leave variable (path_energy.h, ModelSize):
  // elements whose vertices are all fixed are not evaluated, fixed vertices that no
  // other element reads are not modelled. Same path as the full model (false) to
  // solver tolerance; the cost then scales with the free region, not the mesh.
  bool reduce_model = true;
  double relative_tolerance = 1e-10;
  double absolute_tolerance = 1e-12;
  // Once the tolerance is reached, Newton goes on to its rounding floor (or a stall at
  // the rounding level) and returns the iterate of least EL residual: never less
  // accurate than stopping at the tolerance, since the iterates up to there are the
  // same. Only the last solve continues (not continuation or coarse levels); the
  // Ceres solver runs with a tolerance of 0 instead. Accuracy::kReference sets it.
  bool continue_to_rounding_floor = false;
  // Per Newton solve (each continuation level, coarse level and the last solve). The
  // bending-dominated extremes (the plate bent by 0.6 at eta = 1e2,
  // tests/test_extremes.cc) need a couple of hundred iterations, most of them
  // Gauss-Newton while H is indefinite, with a count that depends on the last bits of
  // the platform's libm; 300 leaves a margin.
  int max_iterations = 300;
  // Wall-clock seconds for the whole call (0: no limit): its continuation levels,
  // coarse levels, midpoints and last solve share them. Where the time runs out, the
  // solve in progress stops at its current iterate, each later solve stops before its
  // first step, and the call returns the last solve's path unconverged with
  // Termination::kTimeLimit and the same diagnosis as at the iteration limit. It is
  // checked between iterations, so an iteration in progress ends first. The initial
  // elastic averages (InitialPath::kElasticAverages) are not limited.
  double time_limit_seconds = 0.0;
  // Threads of the Newton solver (element evaluation, the block factorizations, CG) and
  // of Ceres; by default the machine's hardware threads (DefaultNumThreads, types.h).
  // With more than one, OpenBLAS (if it is the process's BLAS) is held at one
  // thread while the solve runs, process-wide, and restored after: its own threads next
  // to the solver's oversubscribe the cores (docs/solvers.md, "Threads").
  int num_threads = DefaultNumThreads();
  // Called once per iteration with a one-line progress message (nullptr: silent).
  std::function<void(const std::string&)> progress;
};

struct InterpolationReport {
  bool converged = false;
  Termination termination = Termination::kConverged;  // why the last solve stopped
  std::string message;       // the same in words, with its numbers
  int iterations = 0;
  double initial_el_residual = 0.0;
  double el_residual = 0.0;  // max-norm of dE at the returned path (free coordinates)
  double tolerance = 0.0;    // the last solve's bound on it (with Newton's rounding floor)
  double path_energy = 0.0;  // K sum_k W[s_{k-1}, s_k]
  double length = 0.0;       // sum_k sqrt(W[s_{k-1}, s_k])
  std::vector<EnergySplit> steps;  // W[s_{k-1}, s_k] per step, k = 1..K
  double seconds = 0.0;
  // Where Newton's time went, over all its solves (coarse levels and midpoints too):
  // element derivatives and assembly, factorizations and linear solves, line search.
  double seconds_derivatives = 0.0;
  double seconds_linear_solves = 0.0;
  double seconds_line_search = 0.0;
  int coarse_iterations = 0;  // Newton iterations spent on coarse levels and midpoints
  // The size of the final K-step solve's model, and of the full model (path_energy.h).
  ModelSize modelled;
  ModelSize full;
  // Multiresolution: one entry per level solved, levels[0] the input mesh (the rest
  // coarser, as in MeshHierarchy); a single-level solve has none. The top-level
  // iterations are the input level's; coarse_iterations includes the coarse levels'.
  struct Level {
    int vertices = 0;
    int iterations = 0;         // the level's last K-step solve
    int coarse_iterations = 0;  // its coarse to fine in K, continuation, midpoints
    double initial_el_residual = 0.0;  // of the last solve's start (the prolonged path)
    double el_residual = 0.0;
    double tolerance = 0.0;     // of its stopping rule
    bool converged = false;
    double seconds = 0.0;       // the level's prolongation and solve
  };
  std::vector<Level> levels;
  double seconds_hierarchy = 0.0;  // building the mesh hierarchy
};

// The number of levels kAutomaticLevels stands for on a mesh of `num_vertices`: 1
// below InterpolationOptions::kMultiresolutionMinVertices, otherwise as many as keep
// the coarsest level at about kMultiresolutionMinVertices / 4 vertices or more (each
// level about a quarter of the one above).
int AutomaticLevels(int num_vertices);

// The discrete geodesic from `a` to `b` with K >= 1 steps (K + 1 shapes, a and b
// included unchanged). Throws shellspace::Error for bad input; a solve that does not
// converge returns its last path with report->converged false.
Path Interpolate(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                 const Material& material, const InterpolationOptions& options = InterpolationOptions(),
                 InterpolationReport* report = nullptr);

}  // namespace shellspace

#endif  // SHELLSPACE_INTERPOLATION_H_
