// Internal: the exact Newton method for an energy over a graph of shapes,
// E = sum_e w_e W[s_{u_e}, s_{d_e}] (model/shape_graph.h), over its free shapes, in the
// reduced unknowns of their VertexDofs (fixed vertices and the rigid-motion gauge
// removed, gauge.h). The path energy E = K sum_k W[s_{k-1}, s_k] over the inner shapes
// of a path is the chain (ShapeGraph::Chain); the means of mean.h are other graphs.
// "Path" below is the vector of all the graph's shapes, constant and free.
//
// The Hessian is assembled into a sparsity pattern built once from the topology and the
// graph (for a path block-tridiagonal over the inner shapes, each block with the vertex
// adjacency of the elements; derivatives/path_hessian_assembly.h), upper triangle
// only, and solved by a supernodal Cholesky of the whole or by CG preconditioned by
// the factors of its diagonal blocks, one per free shape (newton_system.h), the
// symbolic analyses done once. Each iteration costs one evaluation of the elements
// (O(elements segments)) and one linear solve; the line search evaluates E only.
#ifndef SHELLSPACE_SRC_SOLVERS_PATH_NEWTON_H_
#define SHELLSPACE_SRC_SOLVERS_PATH_NEWTON_H_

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
#include "derivatives/path_hessian_assembly.h"
#include "linalg/fill_ordering.h"
#include "model/element_graph.h"
#include "model/model_reduction.h"
#include "model/shape_graph.h"
#include "solvers/segment_groups.h"

namespace shellspace {
namespace internal {

// The Hessian sources and linear solvers are those of interpolation.h.
struct NewtonOptions {
  NewtonLinearSolver linear_solver = NewtonLinearSolver::kBlockPcg;
  // Stop when the Euler-Lagrange residual is <= max(tolerance, the rounding floor),
  // the floor (rounding_floor.h) being the larger of 1e3 eps times the largest sum of
  // absolute element contributions to one gradient entry and 2 eps max_i sum_j |H_ij|
  // |x_j| at the initial path (below it the residual is noise).
  double tolerance = 1e-12;
  // Once EL is within `tolerance`, go on with a target of 0 until the rounding floor
  // (or a stall at the rounding level) and return the iterate of least EL residual:
  // never less accurate than stopping at `tolerance` (the iterates up to there are the
  // same). The report's termination is then kRoundingFloor or kStalled, converged.
  bool continue_to_rounding_floor = false;
  // The residual that picks that iterate, where the caller reports another than the
  // solver's EL (which agrees to rounding); null: the solver's EL.
  std::function<double(const Path&)> continued_residual;
  CholeskyOrdering ordering = CholeskyOrdering::kCholmodDefault;  // of every factorization
  int max_iterations = 200;
  // Wall-clock seconds from the start of the solve after which it stops, unconverged
  // at its current iterate, with Termination::kTimeLimit; 0: no limit.
  double time_limit_seconds = 0.0;
  int num_threads = 2;
  std::function<void(const std::string&)> progress;
};

struct NewtonReport {
  bool converged = false;
  Termination termination = Termination::kConverged;
  std::string message;
  int iterations = 0;
  int shifted_iterations = 0;  // iterations whose Hessian needed a diagonal shift
  int gauss_newton_iterations = 0;  // iterations whose H was indefinite (J^T J factorized instead)
  int indefinite_iterations = 0;    // Gauss-Newton ones and those whose CG met negative curvature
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

// The graph's energy with its reduced gradient and Hessian over the free shapes.
class PathNewtonProblem {
 public:
  // `dofs[b]` are the DOFs of the graph's block b (for a path: inner shape b + 1);
  // `fixed` (may be empty) the fixed-vertex mask of every free shape, excluded from the
  // Euler-Lagrange residual. With `reduce_model` only the elements that touch a
  // non-fixed vertex are evaluated and only the vertices they read enter the pattern
  // (model_reduction.h); the energy of the others is the constant set by
  // SetDroppedEnergy.
  PathNewtonProblem(const Topology& topology, const Material& material, ShapeGraph shapes,
                    std::vector<VertexDofs> dofs, std::vector<bool> fixed, HessianSource source,
                    int num_threads, bool reduce_model = true);

  int num_unknowns() const { return num_unknowns_; }
  int num_threads() const { return num_threads_; }

  // True if a problem constructed from these arguments would have this one's pattern,
  // elements and material (`dofs` compared by their per-vertex counts only).
  bool Matches(const Topology& topology, const Material& material, const ShapeGraph& shapes,
               const std::vector<VertexDofs>& dofs, const std::vector<bool>& fixed, HessianSource source,
               int num_threads, bool reduce_model) const;
  // Takes the DOF bases of `dofs` (the gauge of new shapes); their counts must match
  // (Matches). The pattern, the unknowns' order and everything built on them stay.
  void Rebind(const std::vector<VertexDofs>& dofs);

  // Splits the segments into groups (segment_groups.h: `segment_group[k]` for segment k,
  // 0, 1, ... in segment order) that Energy and Evaluate sum one by one, the shared
  // entries in group order, and deals them, the blocks' factorizations and solves to
  // the processes of `processes` (process_group.h); every process
  // then calls Energy, Evaluate and the Newton method in step. The results do not
  // depend on the number of processes (they do on the groups).
  void SetSegmentGroups(const std::vector<int>& segment_group, const ProcessGroup& processes);
  // Null unless SetSegmentGroups was called.
  const SegmentGroups* segment_groups() const { return groups_.get(); }

  // Records the energy of the left-out elements at `path` (constant while only the
  // unknowns move), so that Energy and Evaluate return the full E.
  void SetDroppedEnergy(const Path& path);

  // What is modelled and what the full model would have.
  ModelSize modelled() const;
  ModelSize full() const;

  // E at `path` (+infinity where a deformed triangle degenerates).
  double Energy(const Path& path) const;

  // E, the reduced gradient, the Euler-Lagrange residual (max-norm of dE over every
  // coordinate of the non-fixed vertices of the free shapes) and, if `hessian` is
  // not null, the reduced Hessian's upper triangle in the fixed pattern.
  // `gradient_scale` (optional): the largest sum of absolute element contributions to
  // one entry of dE, the scale of the rounding error in dE.
  // With `gauss_newton`, the matrix is the Gauss-Newton matrix J^T J of the Ceres
  // functors' residuals instead (positive semi-definite; first-order Jets only), used
  // where the Hessian is indefinite.
  double Evaluate(const Path& path, Eigen::VectorXd* gradient, double* el_residual,
                  Eigen::SparseMatrix<double>* hessian, double* gradient_scale = nullptr,
                  bool gauss_newton = false) const;

  // The pattern the Hessian is assembled into.
  const SparsePattern& pattern() const { return assembly_.pattern(); }

  // The reduced unknowns of block b: [block_offset(b), block_offset(b + 1)).
  int block_offset(int b) const { return b < shapes_.num_blocks() ? block_offset_[b] : num_unknowns_; }
  int num_blocks() const { return shapes_.num_blocks(); }
  const ShapeGraph& shapes() const { return shapes_; }
  // The DOFs of every block, their offsets in this problem's order of unknowns.
  const std::vector<VertexDofs>& dofs() const { return dofs_; }

  // For each reduced unknown, the largest absolute coordinate of its vertex in `path`
  // (the scale of the rounding of that unknown).
  Eigen::VectorXd CoordinateMagnitudes(const Path& path) const;

  // Each free shape += alpha * (the step's reduced unknowns mapped through its DOF basis).
  void Step(const Eigen::VectorXd& step, double alpha, Path* path) const;

 private:
  // Checks the arguments, numbers each block's unknowns in the element graph's order and
  // builds the Hessian's pattern on it.
  PathHessianAssembly MakeAssembly();

  const Topology& topology_;
  Material material_;
  ShapeGraph shapes_;
  std::vector<VertexDofs> dofs_;
  std::vector<bool> fixed_;
  HessianSource source_;
  int num_threads_;
  bool reduce_model_;
  ActiveModel model_;             // the elements evaluated (the graph's elements follow its order)
  // The elements' vertex graph in breadth-first order: the order of each shape's
  // reduced unknowns, of the Hessian's columns and of the element evaluation.
  ElementGraph graph_;
  double dropped_energy_ = 0.0;   // E of the elements left out
  int num_unknowns_ = 0;
  std::vector<int> block_offset_;  // reduced offset of block b at [b]
  PathHessianAssembly assembly_;
  // Evaluate's threads: thread owner[v] writes the gradient entries of vertex v (all
  // free shapes) and the Hessian columns of its nodes. Per-thread copies of the Hessian
  // instead (tens of MB each) would cost as much to zero and sum as the scattering.
  ElementPartition partition_;
  std::shared_ptr<const SegmentGroups> groups_;
  // Evaluate's full-coordinate gradient and its magnitude (kept between calls).
  mutable Eigen::VectorXd full_gradient_, gradient_magnitude_;
};

// The linear solver's state: the factors and their symbolic analyses (path_newton.cc).
class NewtonSolverState;

// What a sequence of solves of one structure can share (a Schild's ladder solves
// a geodesic of the same K, topology and mask on every rung): the problem (pattern,
// unknowns' order, element partition) and the linear solver's symbolic analyses, the
// fill-reducing orderings included. Both are rebuilt only when the structure changes;
// results equal those of fresh objects. A ladder's solves take few iterations, so the
// problem's construction and the analyses (each a good part of one factorization)
// would otherwise weigh on every rung.
class PathNewtonCache {
 public:
  PathNewtonCache();
  ~PathNewtonCache();
  PathNewtonCache(const PathNewtonCache&) = delete;
  PathNewtonCache& operator=(const PathNewtonCache&) = delete;

  // The problem for these arguments (as PathNewtonProblem's constructor): the kept one,
  // rebound to `dofs`, if it Matches them; otherwise a new one, and the solver state is
  // dropped.
  PathNewtonProblem& Problem(const Topology& topology, const Material& material, const ShapeGraph& shapes,
                             std::vector<VertexDofs> dofs, const std::vector<bool>& fixed, HessianSource source,
                             int num_threads, bool reduce_model);
  // The solver state for MinimizePathEnergyNewton on Problem()'s problem.
  NewtonSolverState* solver_state() { return state_.get(); }

 private:
  std::unique_ptr<PathNewtonProblem> problem_;
  std::unique_ptr<NewtonSolverState> state_;
};

// Minimizes the problem's energy by Newton's method from `path` (all the graph's shapes;
// the free ones modified in place).
// `state` (optional, PathNewtonCache::solver_state) keeps the linear solver's symbolic
// analyses for the next solve of the same problem.
NewtonReport MinimizePathEnergyNewton(const PathNewtonProblem& problem, Path* path, const NewtonOptions& options,
                                      NewtonSolverState* state = nullptr);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_PATH_NEWTON_H_
