// shellspace/reference.h
//
// Hand-derived reference for the elastic energy W[s, s~] = W_mem + eta * W_bend,
// independent of Ceres and of automatic differentiation: the energy evaluated
// directly from its formulas (the membrane density Wd(G) of G = g^{-1} g~, not the
// least-squares form; the Discrete Shells hinge term), its gradients with respect to
// the undeformed shape s and the deformed shape s~, and the three Hessian blocks,
// each written out by hand with the chain rule. Conventions:
// docs/energies.md. This is the yardstick the Ceres functors are tested
// against; it is also a usable (and fast) way to get exact second derivatives.
//
// Ordering: 3m unknowns per shape, vertex-major (x0, y0, z0, x1, ...).
// hess_mixed(a, b) = d^2 W / (d s_a d s~_b): rows undeformed, columns deformed.
//
// Dihedral angle convention (shared with the Ceres functors): for a hinge (i, j, k, l)
// (see shellspace/topology.h), with e = x_j - x_i, n0 = e x (x_k - x_i),
// n1 = (x_l - x_i) x e,
//     theta = atan2( (n0 x n1) . e / |e|,  n0 . n1 ),
// 0 for a flat hinge, positive where the hinge is convex seen from the normal side
// (e.g. at every edge of a convex closed surface with outward normals).
//
// Cost: O(faces + hinges), a constant per element (an 18 x 18 Hessian per triangle,
// 24 x 24 per hinge); the Hessians' assembly into sparse matrices dominates.
#ifndef SHELLSPACE_REFERENCE_H_
#define SHELLSPACE_REFERENCE_H_

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "shellspace/material.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {
namespace reference {

// What to evaluate. `membrane` / `bending` choose the terms (an unselected term
// contributes 0 to every output); `gradients` / `hessians` choose the outputs.
// Outputs not asked for are left empty (size 0); the energies are always computed.
// The sparsity pattern of the Hessians depends only on the topology and on the
// selected terms, never on the values (explicit zeros are kept, e.g. for eta = 0).
struct Selection {
  bool membrane = true;
  bool bending = true;
  bool gradients = true;
  bool hessians = true;
};

struct Derivatives {
  double membrane = 0.0;  // W_mem
  double bending = 0.0;   // eta * W_bend (weighted), so membrane + bending = total
  double total = 0.0;
  Eigen::VectorXd grad_undeformed;  // dW/ds,  3m
  Eigen::VectorXd grad_deformed;    // dW/ds~, 3m
  Eigen::SparseMatrix<double> hess_undeformed;  // d2W/ds2,    3m x 3m, symmetric
  Eigen::SparseMatrix<double> hess_deformed;    // d2W/ds~2,   3m x 3m, symmetric
  Eigen::SparseMatrix<double> hess_mixed;       // d2W/ds ds~, 3m x 3m
};

// W[s, s~] and its derivatives, as selected. Throws shellspace::Error on size
// mismatch, on a vertex index out of range and on an invalid material
// (Material::Validate). Non-finite values (a degenerate deformed triangle) are
// returned as they are (+inf energy), not thrown.
Derivatives ElasticEnergyDerivatives(const Topology& topology, const Positions& undeformed,
                                     const Positions& deformed, const Material& material,
                                     const Selection& selection = Selection());

// One triangle: A_t Wd(g^{-1} g~). Unknown order x0, x1, x2 (undeformed), then
// y0, y1, y2 (deformed), 3 coordinates each.
struct MembraneElement {
  double energy = 0.0;
  Eigen::Matrix<double, 18, 1> gradient;
  Eigen::Matrix<double, 18, 18> hessian;
};
// How much of an element to evaluate: the value, also the gradient, or also the
// Hessian (what is not evaluated is left unset).
enum class ElementOrder { kValue = 0, kGradient = 1, kHessian = 2 };
// With respect to which shapes: both, or only the undeformed x (the deformed shape
// held fixed: the gradient's x half and the Hessian's x-x block are computed, the rest
// is zero) or only the deformed y. A path's first and last segments need one side only (their end shape
// is fixed), which skips most of an element's second derivatives.
enum class ElementVariables { kBoth, kUndeformed, kDeformed };

MembraneElement MembraneTriangle(const Eigen::Vector3d x[3], const Eigen::Vector3d y[3],
                                 double mu, double lambda,
                                 ElementOrder order = ElementOrder::kHessian,
                                 ElementVariables variables = ElementVariables::kBoth);

// One hinge, unweighted (no eta): 3 |e|^2 / (A_0 + A_1) * (theta - theta~)^2 with the
// difference wrapped into (-pi, pi]. Unknown order x_i, x_j, x_k, x_l (undeformed),
// then the same four deformed vertices.
struct HingeElement {
  double energy = 0.0;
  Eigen::Matrix<double, 24, 1> gradient;
  Eigen::Matrix<double, 24, 24> hessian;
};
HingeElement HingeBending(const Eigen::Vector3d x[4], const Eigen::Vector3d y[4],
                          ElementOrder order = ElementOrder::kHessian,
                          ElementVariables variables = ElementVariables::kBoth);

// The dihedral angle of the hinge (x_i, x_j, x_k, x_l) in the convention above.
double DihedralAngle(const Eigen::Vector3d& xi, const Eigen::Vector3d& xj,
                     const Eigen::Vector3d& xk, const Eigen::Vector3d& xl);

}  // namespace reference
}  // namespace shellspace

#endif  // SHELLSPACE_REFERENCE_H_
