// shellspace/eigenmodes.h
//
// Eigenmodes of the metric at a shape (paper sections 3 and 5, Figs. 8 and 9;
// conventions docs/energies.md; method: docs/solvers.md).
//
// The metric at s is G = 1/2 d_2^2 W[s, s] (MetricMatrix, metric.h). Its kernel is
// exactly the infinitesimal rigid motions (paper Theorem 2), 6 per connected component.
//
// MetricEigenmodes solves the generalized problem G v = lambda M v with the lumped
// mass matrix M = diag(a_v I_3) (a_v: a third of the area of the triangles at vertex
// v), so that eigenvalues and modes approximate those of the continuous metric
// independently of the mesh resolution; or, with `generalized` off, the plain problem
// G v = lambda v. Units: lambda in mu (energy per area per length^2 of displacement)
// for the generalized problem. Modes are M-orthonormal (v_i^T M v_j = delta_ij; plain:
// orthonormal), m x 3 like a shape, and sorted by increasing lambda.
//
// Method: Spectra's Lanczos (SymEigsShiftSolver) in shift-invert mode on the
// symmetric standard problem M^{-1/2} G M^{-1/2} y = lambda y, v = M^{-1/2} y, with a
// negative shift sigma so that G - sigma M is positive definite and factorized once by
// CHOLMOD (supernodal Cholesky). The 6 num_components eigenvalues nearest 0 are the
// rigid motions: they are computed too, returned in `rigid_values` and excluded from
// `values` / `modes`. Cost: one sparse Cholesky of the 3m x 3m matrix and one pair of
// triangular solves per Lanczos operation.
#ifndef SHELLSPACE_EIGENMODES_H_
#define SHELLSPACE_EIGENMODES_H_

#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>

#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/metric.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

struct EigenmodeOptions {
  int num_modes = 6;         // non-trivial modes wanted (>= 1)
  bool generalized = true;   // G v = lambda M v with the lumped mass; false: G v = lambda v
  HessianSource hessian = HessianSource::kHandDerived;
  // sigma = -shift_scale * trace(G) / trace(M) (a tiny negative shift).
  double shift_scale = 1e-6;
  double tolerance = 1e-10;  // Spectra's relative tolerance on the Ritz values
  int max_iterations = 1000; // Spectra restarts
};

struct Eigenmodes {
  Eigen::VectorXd values;              // num_modes smallest non-trivial eigenvalues, ascending
  std::vector<Positions> modes;        // the eigenvectors, m x 3, M-orthonormal
  Eigen::VectorXd rigid_values;        // the 6 num_components excluded ones (~0)
  Eigen::VectorXd mass;                // the diagonal of M (3m; all ones if plain)
  double shift = 0.0;                  // sigma used
  int iterations = 0;                  // Spectra restarts
  int operations = 0;                  // shift-invert solves
  double seconds = 0.0;
};

// Throws shellspace::Error for bad input, a non-positive-definite G - sigma M (e.g. a
// degenerate triangle), or when Spectra does not converge.
Eigenmodes MetricEigenmodes(const Topology& topology, const Positions& shape, const Material& material,
                            const EigenmodeOptions& options = EigenmodeOptions());

}  // namespace shellspace

#endif  // SHELLSPACE_EIGENMODES_H_
