// shellspace/metric.h
//
// The metric of the space of shells at a shape s and its mass (paper section 3;
// conventions docs/energies.md). The metric is g_s(v, w) = 1/2 Hess_2 W[s, .](v, w) at
// s~ = s: the elastic energy's Hessian in its deformed argument at the rest state, a
// symmetric positive semi-definite 3m x 3m matrix (vertex-major like Positions' data,
// 3 x 3 blocks for the vertex pairs of every triangle and hinge) whose kernel is
// exactly the infinitesimal rigid motions, 6 per connected component (paper
// Theorem 2). Units: mu (energy per length^2 of displacement).
#ifndef SHELLSPACE_METRIC_H_
#define SHELLSPACE_METRIC_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// Hess_2 W[shape, .] at shape: the Hessian of the elastic energy in its deformed
// argument at the rest state, twice the metric g of the space of shells there
// (g = 1/2 Hess_2 W, MetricMatrix). A symmetric positive semi-definite 3m x 3m matrix
// (3 x 3 blocks for the vertex pairs of every triangle and hinge; vertex-major like
// Positions' data) whose kernel holds the rigid motions (6 per connected component).
// Computed as J^T J, J the Jacobian of the Ceres functors' residuals at the rest state,
// where they vanish, which makes it the exact Hessian (docs/energies.md), by first-order
// Jets: about as cheap as a gradient. Equal to -M(shape, shape), the extrapolation
// Jacobian at s_{k+1} = s_k = shape (extrapolation.h). Throws shellspace::Error for bad
// sizes, an invalid material or a degenerate triangle.
Eigen::SparseMatrix<double> RestHessian(const Topology& topology, const Positions& shape, const Material& material,
                                        int num_threads = 1);

// G = 1/2 d_2^2 W[s, s] from the chosen source: the hand-derived Hessian (reference.h),
// or autodiff (1/2 RestHessian). They agree to rounding.
Eigen::SparseMatrix<double> MetricMatrix(const Topology& topology, const Positions& shape, const Material& material,
                                         HessianSource source = HessianSource::kHandDerived);

// The lumped mass: a_v = sum of the areas of the triangles at v, / 3 (m entries; they
// sum to the area). M = diag(a_v I_3) is the mass matrix of eigenmodes.h and the
// weights of holonomy's L2 distance (transport.h).
Eigen::VectorXd LumpedVertexAreas(const Topology& topology, const Positions& shape);

}  // namespace shellspace

#endif  // SHELLSPACE_METRIC_H_
