// shellspace/elastic_energy.h
//
// The elastic energy W[s, s~] = W_mem[s, s~] + eta * W_bend[s, s~] of deforming the
// undeformed shape s into the deformed shape s~ (not symmetric), built from the
// Ceres functors of membrane_cost.h and bending_cost.h.
//
//  - AddElasticEnergy adds weight * W[s, s~] to anyone's ceres::Problem, one residual
//    block per triangle (4 residuals) and per interior edge (1 residual), with the
//    per-vertex parameter blocks (3 doubles) inside the caller's two arrays of 3m
//    doubles. Ceres' cost (1/2 sum r^2) of these blocks equals weight * W exactly.
//  - ElasticEnergy evaluates W and its split with the same residual code in double.
// Conventions and units: docs/energies.md. Cost: O(faces + hinges) per evaluation.
#ifndef SHELLSPACE_ELASTIC_ENERGY_H_
#define SHELLSPACE_ELASTIC_ENERGY_H_

#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <ceres/problem.h>

#include "shellspace/material.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// W and its parts; bending is the weighted contribution eta * W_bend, so
// membrane + bending = total.
struct EnergySplit {
  double membrane = 0.0;
  double bending = 0.0;
  double total = 0.0;
};

struct ElasticEnergyOptions {
  // Multiplies the whole energy (K for one step of a K-step path energy).
  double weight = 1.0;
  bool membrane = true;
  bool bending = true;
  // The undeformed shape is data, not a variable: use the functors with precomputed
  // rest quantities over the deformed blocks only (cheaper). The undeformed array is
  // then only read while building and not referenced by the problem.
  bool undeformed_constant = false;
};

// Residual block ids per term, in face order and in topology.hinges order, so that
// callers can remove or reweight them.
struct ElasticEnergyBlocks {
  std::vector<ceres::ResidualBlockId> membrane;
  std::vector<ceres::ResidualBlockId> bending;
};

// Adds options.weight * W[s, s~] to `problem`. `undeformed` and `deformed` point to
// 3 * topology.num_vertices doubles each (vertex-major); vertex v's parameter block
// is pointer + 3 v. The bending term is skipped when eta = 0. The problem does not
// take ownership of the arrays, which must outlive it.
ElasticEnergyBlocks AddElasticEnergy(ceres::Problem* problem, const Topology& topology,
                                     double* undeformed, double* deformed,
                                     const Material& material,
                                     const ElasticEnergyOptions& options = ElasticEnergyOptions());

// W[s, s~] evaluated with the functors' residual code in double precision. A
// degenerate deformed triangle gives +infinity.
EnergySplit ElasticEnergy(const Topology& topology, const Positions& undeformed,
                          const Positions& deformed, const Material& material);
// The same with options.weight and the terms chosen by options.membrane and
// options.bending (a term switched off is not evaluated and reported as 0).
EnergySplit ElasticEnergy(const Topology& topology, const Positions& undeformed,
                          const Positions& deformed, const Material& material,
                          const ElasticEnergyOptions& options);

// W[s, s~] with its gradients and Hessian blocks, computed from the same functors by
// nested Jets (shellspace/element_derivatives.h): exact, no hand-written derivative.
// Ordering and conventions as in shellspace/reference.h (vertex-major 3m unknowns;
// hess_mixed(a, b) = d2W / (ds_a ds~_b)). Meant for checking and for small meshes:
// nested Jets over the 24 unknowns of a hinge are much slower than first derivatives.
struct ElasticEnergyDerivatives {
  EnergySplit energy;
  Eigen::VectorXd grad_undeformed;
  Eigen::VectorXd grad_deformed;
  Eigen::SparseMatrix<double> hess_undeformed;
  Eigen::SparseMatrix<double> hess_deformed;
  Eigen::SparseMatrix<double> hess_mixed;
};
ElasticEnergyDerivatives AutodiffElasticEnergyDerivatives(const Topology& topology,
                                                          const Positions& undeformed,
                                                          const Positions& deformed,
                                                          const Material& material);

}  // namespace shellspace

#endif  // SHELLSPACE_ELASTIC_ENERGY_H_
