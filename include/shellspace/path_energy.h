// shellspace/path_energy.h
//
// The discrete path energy E[s_0, ..., s_K] = K sum_{k=1..K} W[s_{k-1}, s_k] (time step
// 1/K) and the Ceres problem that minimizes it over the inner shapes with the end
// shapes fixed (paper section 4; conventions docs/energies.md).
//
// AddPathEnergy builds that problem inside anyone's ceres::Problem: one parameter
// block of 3 doubles per vertex of every inner shape, inside the caller's arrays
// (path[k].data() + 3 v). s_0 and s_K are constant: the first step uses the functors
// with precomputed rest data (its undeformed shape is s_0), the last step holds s_K's
// blocks constant. Fixed vertices (a mask) are constant blocks in every inner shape.
// The model is reduced to what the fixed vertices leave variable: residual blocks
// whose vertices are all fixed touch no variable and are not added, so a fixed vertex
// that no kept block reads has no parameter block at all, and a term that is off (or
// bending with eta = 0) adds no block. Optionally the rigid-motion gauge of each inner
// shape is removed (gauge.h). The problem's cost equals E exactly without fixed
// vertices, and E minus the constant energy of the left-out blocks with them (the
// minimizers are the same). Callers may add their own residuals and solve with their
// own options. Cost: K (faces + hinges) residual blocks; evaluating E or the
// Euler-Lagrange residual is one pass over them.
#ifndef SHELLSPACE_PATH_ENERGY_H_
#define SHELLSPACE_PATH_ENERGY_H_

#include <vector>

#include <ceres/problem.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/gauge.h"
#include "shellspace/material.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// A discrete path: K + 1 shapes of one topology, s_0 .. s_K.
using Path = std::vector<Positions>;

struct PathEnergyOptions {
  std::vector<bool> fixed;    // fixed[v]: vertex v constant in every inner shape (empty: none)
  bool remove_gauge = true;   // pin A, B, C of each inner shape (gauge.h)
  bool membrane = true;       // include the membrane term
  bool bending = true;        // include the bending term (skipped anyway when eta = 0)
  // Leave out the residual blocks whose vertices are all fixed (false: every block of
  // the terms in use, the full model, e.g. to compare against).
  bool reduce_model = true;
};

// The size of a path-energy model over K steps: what a solver built ("modelled"), or
// what the full model, with every vertex of every inner shape and every element of
// every step for the terms in use, would have.
struct ModelSize {
  long long variables = 0;        // free coordinates: unknowns after fixed vertices (and the gauge)
  long long vertices = 0;         // vertex parameter blocks of the inner shapes (free and fixed ones read)
  long long membrane_blocks = 0;  // membrane residual blocks (one per triangle and step)
  long long bending_blocks = 0;   // bending residual blocks (one per interior edge and step)
};

struct PathEnergyBlocks {
  // steps[k - 1]: the residual blocks of K W[s_{k-1}, s_k].
  std::vector<ElasticEnergyBlocks> steps;
  // dofs[k - 1]: the degrees of freedom of inner shape k (k = 1 .. K - 1).
  std::vector<VertexDofs> dofs;
  int num_free_coordinates = 0;  // sum of the DOFs of all inner shapes
  ModelSize modelled;  // what was added to the problem
  ModelSize full;      // what the full model would have
};

// Adds E to `problem`; `path` holds K + 1 >= 2 shapes whose memory the problem uses
// (it must outlive the problem and must not be resized). Throws shellspace::Error on
// inconsistent sizes.
PathEnergyBlocks AddPathEnergy(ceres::Problem* problem, const Topology& topology, Path* path,
                               const Material& material, const PathEnergyOptions& options = PathEnergyOptions());

// E, the discrete length L = sum_k sqrt(W_k) and the per-step energies W_k =
// W[s_{k-1}, s_k] of a path (E >= L^2, with equality iff the W_k are equal).
struct PathEnergySummary {
  double energy = 0.0;
  double length = 0.0;
  std::vector<EnergySplit> steps;
};
// The steps are evaluated on up to `num_threads` threads (results do not depend on it).
PathEnergySummary EvaluatePathEnergy(const Topology& topology, const Path& path, const Material& material,
                                     int num_threads = 1);

// The Euler-Lagrange residual of a path: the max-norm of dE with respect to every
// coordinate of the non-fixed vertices of the inner shapes, from the hand-derived
// gradients (reference.h):
//     dE/ds_k = K (d2 W[s_{k-1}, s_k] + d1 W[s_k, s_{k+1}]),  k = 1 .. K - 1.
// Zero exactly at a discrete geodesic (also in the gauge-pinned directions, since E is
// invariant under rigid motions of each inner shape). 0 for K = 1. Only the elements
// that touch a non-fixed vertex are evaluated (the others do not enter). The steps'
// gradients are computed on up to `num_threads` threads (the result does not depend
// on it).
double PathEulerLagrangeResidual(const Topology& topology, const Path& path, const Material& material,
                                 const std::vector<bool>& fixed = {}, int num_threads = 1);

// The linear blend (1 - t) a + t b.
Positions Blend(const Positions& a, const Positions& b, double t);

}  // namespace shellspace

#endif  // SHELLSPACE_PATH_ENERGY_H_
