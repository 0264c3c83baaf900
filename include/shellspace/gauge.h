// shellspace/gauge.h
//
// The rigid-motion gauge of a shape that is a variable, and the degrees of freedom
// (DOFs) that remain.
//
// W[s, s~] is invariant under separate rigid motions of s and of s~, so every shape
// that is solved for (an inner shape of a path, the result of an extrapolation step)
// is determined only up to a rigid motion: 6 directions per connected component in
// which energy, gradient and Hessian do not change. shellspace removes them exactly,
// without changing the solution's shape, by constraining three vertices A, B, C of
// each component that has no fixed vertices:
//   A is held at its current position,
//   B may move only along the line through A and B (its current positions),
//   C may move only in the plane through A, B and C.
// Every configuration can be moved rigidly to satisfy these constraints (translate A
// back, rotate B onto the line, rotate about that line to bring C into the plane), so
// the constrained problem has the same minimizers and roots up to a rigid motion,
// and the constrained Hessian is non-singular where the metric is (its kernel is
// exactly the rigid motions, paper Theorem 2). Fixed vertices take the place of A and
// B where a component has them: one fixed vertex leaves 3 rotations (pin B and C),
// fixed vertices on a line leave 1 (pin C), three non-collinear ones leave none.
// A, B and C are chosen far apart for a well-conditioned gauge: A nearest the
// component's centroid, B farthest from A, C farthest from the line AB.
//
// VertexDofs says, for every vertex, the subspace in which it may move: dims 3 (free),
// 2 (C), 1 (B) or 0 (A, or fixed), spanned by the first `dims` columns of `basis`
// (orthonormal). The same constraints serve the Ceres problems (as a
// SubspaceManifold on the parameter blocks of B and C, A and fixed vertices constant)
// and shellspace's own Newton solvers (as a reduced set of unknowns). Cost: O(m) per
// component to choose A, B, C.
#ifndef SHELLSPACE_GAUGE_H_
#define SHELLSPACE_GAUGE_H_

#include <array>
#include <vector>

#include <Eigen/Core>
#include <ceres/manifold.h>
#include <ceres/problem.h>

#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

struct VertexDofs {
  // dims[v] in {0, 1, 2, 3}; basis[v].leftCols(dims[v]) spans vertex v's motion.
  std::vector<int> dims;
  std::vector<Eigen::Matrix3d> basis;
  // offset[v]: index of vertex v's first reduced unknown; num_dofs in total.
  std::vector<int> offset;
  int num_dofs = 0;
  // The gauge vertices (A, B, C) chosen per component, -1 where none was needed.
  std::vector<std::array<int, 3>> gauge_vertices;
};

// The DOFs of a variable shape: fixed vertices (fixed[v] true; empty = none) get 0;
// if `remove_gauge`, A, B, C as above in each component. Throws shellspace::Error if
// `fixed` has the wrong size or a component is too degenerate to fix a gauge in
// (all its vertices on one line).
VertexDofs ChooseVertexDofs(const Topology& topology, const Positions& shape,
                            const std::vector<bool>& fixed, bool remove_gauge = true);

// A vertex constrained to an affine subspace: x = x0 + B z with B a 3 x k orthonormal
// basis, k = 1 or 2. Plus(x, d) = x + B d, Minus(y, x) = B^T (y - x).
class SubspaceManifold : public ceres::Manifold {
 public:
  SubspaceManifold(const Eigen::Matrix3d& basis, int dims);
  int AmbientSize() const override { return 3; }
  int TangentSize() const override { return dims_; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;

 private:
  Eigen::Matrix3d basis_;
  int dims_;
};

// Makes the Ceres parameter blocks of `shape` (3 doubles per vertex) follow `dofs`:
// vertices with 0 DOFs constant, 1 or 2 a SubspaceManifold (owned by the problem),
// 3 untouched. Vertices whose block is not in the problem are skipped.
void ApplyVertexDofs(const VertexDofs& dofs, double* shape, ceres::Problem* problem);

}  // namespace shellspace

#endif  // SHELLSPACE_GAUGE_H_
