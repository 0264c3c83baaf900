// Internal: the exact Newton method for the path energy E = K sum_k W[s_{k-1}, s_k]
// over the inner shapes of a path, in the reduced unknowns of their VertexDofs
// (fixed vertices and the rigid-motion gauge removed, gauge.h).
//
// The Hessian is assembled into a sparsity pattern built once from the topology (a
// block-tridiagonal matrix over the inner shapes, each block with the vertex
// adjacency of the elements), upper triangle only, and factorized by CHOLMOD's
// supernodal Cholesky with the symbolic analysis done once.
#ifndef SHELLSPACE_SRC_PATH_NEWTON_H_
#define SHELLSPACE_SRC_PATH_NEWTON_H_

#include <array>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "shellspace/gauge.h"
#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/path_energy.h"
#include "shellspace/topology.h"
#include "model/model_reduction.h"

namespace shellspace {
namespace internal {

// The Hessian sources and linear solvers are those of interpolation.h.
struct NewtonOptions {
  NewtonLinearSolver linear_solver = NewtonLinearSolver::kBlockPcg;
  // Stop when the Euler-Lagrange residual is <= max(tolerance, the rounding floor),
  // the floor being the larger of 1e3 eps times the largest sum of absolute element
  // contributions to one gradient entry and 2 eps max_i sum_j |H_ij| |x_j| at the
  // initial path (below it the residual is noise).
  double tolerance = 1e-12;
  int ordering = -1;  // CHOLMOD ordering (CHOLMOD_AMD, ...), -1: CHOLMOD's default
  int max_iterations = 200;
  int num_threads = 2;
  std::function<void(const std::string&)> progress;
};

struct NewtonReport {
  bool converged = false;
  Termination termination = Termination::kConverged;
  std::string message;
  int iterations = 0;
  int shifted_iterations = 0;  // iterations whose Hessian needed a diagonal shift
  int gauss_newton_iterations = 0;  // iterations whose H was indefinite (J^T J used; see the .cc)
  int cg_iterations = 0;       // in total, with kBlockPcg
  int chord_iterations = 0;    // steps on the previous iterate's Hessian (kBlockPcg)
  int factorizations = 0;      // of H (or its blocks), not counting the Gauss-Newton ones
  double initial_el_residual = 0.0;
  double el_residual = 0.0;
  double tolerance = 0.0;  // the tolerance applied (with the rounding floor)
  double energy = 0.0;
  std::vector<double> el_history;  // EL residual at the start of each iteration
  // Wall time spent in each part.
  double seconds_derivatives = 0.0;
  double seconds_factorization = 0.0;
  double seconds_line_search = 0.0;
  double seconds_total = 0.0;
};

// The path energy with its reduced gradient and Hessian over the inner shapes.
class PathNewtonProblem {
 public:
  // `dofs[k - 1]` are the DOFs of inner shape k = 1 .. K - 1; `fixed` (may be empty)
  // the fixed-vertex mask, excluded from the Euler-Lagrange residual. With
  // `reduce_model` only the elements that touch a non-fixed vertex are evaluated and
  // only the vertices they read enter the pattern (model_reduction.h); the energy of
  // the others is the constant set by SetDroppedEnergy.
  PathNewtonProblem(const Topology& topology, const Material& material, int num_steps,
                    std::vector<VertexDofs> dofs, std::vector<bool> fixed, HessianSource source,
                    int num_threads, bool reduce_model = true);

  int num_unknowns() const { return num_unknowns_; }
  int num_threads() const { return num_threads_; }

  // True if a problem constructed from these arguments would have this one's pattern,
  // elements and material (`dofs` compared by their per-vertex counts only).
  bool Matches(const Topology& topology, const Material& material, int num_steps,
               const std::vector<VertexDofs>& dofs, const std::vector<bool>& fixed, HessianSource source,
               int num_threads, bool reduce_model) const;
  // Takes the DOF bases of `dofs` (the gauge of new shapes); their counts must match
  // (Matches). The pattern, the unknowns' order and everything built on them stay.
  void Rebind(const std::vector<VertexDofs>& dofs);

  // Records the energy of the left-out elements at `path` (constant while only the
  // unknowns move), so that Energy and Evaluate return the full E.
  void SetDroppedEnergy(const Path& path);

  // What is modelled and what the full model would have.
  ModelSize modelled() const;
  ModelSize full() const;

  // E at `path` (+infinity where a deformed triangle degenerates).
  double Energy(const Path& path) const;

  // E, the reduced gradient, the Euler-Lagrange residual (max-norm of dE over every
  // coordinate of the non-fixed vertices of the inner shapes) and, if `hessian` is
  // not null, the reduced Hessian's upper triangle in the fixed pattern.
  // `gradient_scale` (optional): the largest sum of absolute element contributions to
  // one entry of dE, the scale of the rounding error in dE.
  // With `gauss_newton`, the matrix is the Gauss-Newton matrix J^T J of the Ceres
  // functors' residuals instead (positive semi-definite; first-order Jets only), used
  // where the Hessian is indefinite.
  double Evaluate(const Path& path, Eigen::VectorXd* gradient, double* el_residual,
                  Eigen::SparseMatrix<double>* hessian, double* gradient_scale = nullptr,
                  bool gauss_newton = false) const;

  // The pattern (values zero) the Hessian is assembled into.
  const Eigen::SparseMatrix<double>& pattern() const { return pattern_; }

  // The reduced unknowns of inner shape k: [shape_offset(k), shape_offset(k + 1)).
  int shape_offset(int k) const { return k < num_steps_ ? shape_offset_[k] : num_unknowns_; }
  int num_steps() const { return num_steps_; }

  // For each reduced unknown, the largest absolute coordinate of its vertex in `path`
  // (the scale of the rounding of that unknown).
  Eigen::VectorXd CoordinateMagnitudes(const Path& path) const;

  // path[k] += alpha * (the step's reduced unknowns mapped through the DOF bases).
  void Step(const Eigen::VectorXd& step, double alpha, Path* path) const;

 private:
  struct Node {
    int shape;   // inner shape index 1 .. K - 1
    int vertex;
  };
  void BuildPattern();
  void BuildPartition();
  // Adds one element's gradient (to full_gradient_, gradient_magnitude_) and Hessian
  // (to `values`, if not null) where `thread` owns the vertex (see partition_).
  template <int kNumVertices>
  void Scatter(int thread, int step, const std::array<int, kNumVertices>& vertices,
               const std::array<int, kNumVertices * kNumVertices>& slots, const double* gradient,
               const double* hessian, int ld, double* values) const;

  const Topology& topology_;
  Material material_;
  int num_steps_;
  std::vector<VertexDofs> dofs_;
  std::vector<bool> fixed_;
  HessianSource source_;
  int num_threads_;
  bool reduce_model_;
  ActiveModel model_;             // the elements evaluated (face_slots_, hinge_slots_ follow its order)
  double dropped_energy_ = 0.0;   // E of the elements left out
  int num_unknowns_ = 0;
  std::vector<int> shape_offset_;  // reduced offset of inner shape k at [k]
  // Vertex adjacency through elements (each vertex's neighbours, itself included),
  // and per element the slot of vertex b in the neighbour list of vertex a.
  std::vector<std::vector<int>> neighbours_;  // sorted by rank_
  // A breadth-first vertex order (order_[i]: the vertex of rank i; rank_ its inverse),
  // the order of each shape's reduced unknowns and of the element evaluation.
  std::vector<int> order_, rank_;
  std::vector<std::array<int, 9>> face_slots_;
  std::vector<std::array<int, 16>> hinge_slots_;
  // position_[k][v][2 * slot + rel][j]: position in the CSC values of the first row of
  // node (k - rel, neighbours_[v][slot]) in column j of node (k, v), or -1 if that
  // block is not stored (lower triangle or no DOFs). rel 0: same shape, 1: previous.
  std::vector<std::vector<std::vector<std::array<int, 3>>>> position_;
  Eigen::SparseMatrix<double> pattern_;
  // Evaluate's threads: thread owner[v] writes the gradient entries of vertex v (all
  // shapes) and the Hessian columns of its nodes; faces[t] and hinges[t] (indices into
  // the active model's lists) are the elements touching a vertex of thread t. With
  // per-thread copies of the Hessian instead (tens of MB each, faces K = 8: ~100 MB),
  // zeroing and summing them cost as much as the scattering.
  struct Partition {
    std::vector<int> owner;
    std::vector<std::vector<int>> faces, hinges;
  };
  Partition partition_;
  // Evaluate's full-coordinate gradient and its magnitude (kept between calls).
  mutable Eigen::VectorXd full_gradient_, gradient_magnitude_;
};

// The linear solver's state: the factors and their symbolic analyses (path_newton.cc).
class NewtonSolverState;

// What a sequence of path solves of one structure can share (a Schild's ladder solves
// a geodesic of the same K, topology and mask on every rung): the problem (pattern,
// unknowns' order, element partition) and the linear solver's symbolic analyses, the
// fill-reducing orderings included. Both are rebuilt only when the structure changes;
// results equal those of fresh objects. Faces, a transport: a problem took 33 ms on
// average to build (K = 2 and 4), and a K = 4 diagonal's first factorization 185-197
// ms against 119 ms for a later one (the three blocks' analyses).
class PathNewtonCache {
 public:
  PathNewtonCache();
  ~PathNewtonCache();
  PathNewtonCache(const PathNewtonCache&) = delete;
  PathNewtonCache& operator=(const PathNewtonCache&) = delete;

  // The problem for these arguments (as PathNewtonProblem's constructor): the kept one,
  // rebound to `dofs`, if it Matches them; otherwise a new one, and the solver state is
  // dropped.
  PathNewtonProblem& Problem(const Topology& topology, const Material& material, int num_steps,
                             std::vector<VertexDofs> dofs, const std::vector<bool>& fixed, HessianSource source,
                             int num_threads, bool reduce_model);
  // The solver state for MinimizePathEnergyNewton on Problem()'s problem.
  NewtonSolverState* solver_state() { return state_.get(); }

 private:
  std::unique_ptr<PathNewtonProblem> problem_;
  std::unique_ptr<NewtonSolverState> state_;
};

// Minimizes the path energy by Newton's method from `path` (modified in place).
// `state` (optional, PathNewtonCache::solver_state) keeps the linear solver's symbolic
// analyses for the next solve of the same problem.
NewtonReport MinimizePathEnergyNewton(const PathNewtonProblem& problem, Path* path, const NewtonOptions& options,
                                      NewtonSolverState* state = nullptr);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_PATH_NEWTON_H_
