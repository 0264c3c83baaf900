// Internal: the maps between a shape's coordinates and its reduced unknowns
// (VertexDofs, gauge.h): vertex v's unknowns z_v = z[offset[v] .. offset[v] + dims[v])
// move it along basis[v].leftCols(dims[v]) =: B_v. Prolong adds a reduced step to the
// positions (x_v += alpha B_v z_v); Restrict maps a coordinate vector (a gradient or
// residual, 3 entries per vertex) to the unknowns (z_v = B_v^T g_v). Vertices without
// unknowns are left alone. Cost: O(vertices).
#ifndef SHELLSPACE_SRC_MODEL_VERTEX_DOFS_H_
#define SHELLSPACE_SRC_MODEL_VERTEX_DOFS_H_

#include <Eigen/Core>

#include "shellspace/gauge.h"
#include "shellspace/types.h"

namespace shellspace {
namespace internal {

// x += alpha P z, z pointing at the shape's first reduced unknown.
inline void Prolong(const VertexDofs& dofs, const double* z, double alpha, Positions* x) {
  for (int v = 0; v < static_cast<int>(dofs.dims.size()); ++v) {
    if (dofs.dims[v] == 0) continue;
    const Eigen::Vector3d delta =
        dofs.basis[v].leftCols(dofs.dims[v]) * Eigen::Map<const Eigen::VectorXd>(z + dofs.offset[v], dofs.dims[v]);
    x->row(v) += alpha * delta.transpose();
  }
}

// z = P^T g, g holding 3 entries per vertex (entry 3 v + c), z the shape's first
// reduced unknown.
inline void Restrict(const VertexDofs& dofs, const double* g, double* z) {
  for (int v = 0; v < static_cast<int>(dofs.dims.size()); ++v)
    if (dofs.dims[v] > 0)
      Eigen::Map<Eigen::VectorXd>(z + dofs.offset[v], dofs.dims[v]) =
          dofs.basis[v].leftCols(dofs.dims[v]).transpose() * Eigen::Map<const Eigen::Vector3d>(g + 3 * v);
}

// z_v = max_c |x_v,c| for each unknown of vertex v: the scale of its rounding.
inline void RestrictMagnitudes(const VertexDofs& dofs, const Positions& x, double* z) {
  for (int v = 0; v < static_cast<int>(dofs.dims.size()); ++v)
    if (dofs.dims[v] > 0)
      Eigen::Map<Eigen::VectorXd>(z + dofs.offset[v], dofs.dims[v]).setConstant(x.row(v).cwiseAbs().maxCoeff());
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_MODEL_VERTEX_DOFS_H_
