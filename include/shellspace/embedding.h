// shellspace/embedding.h
//
// The shell energy terms as building blocks of a ceres::Problem that someone else owns
// (registration, template fitting, rigs): add the elastic energy W[s, s~] of two shapes
// or the path energy of a sequence of shapes, for all elements or a subset, with a loss
// function per term; get the residual block ids back; evaluate the energy and its split
// from those blocks later; remove them again. Guide with examples: docs/embedding.md.
//
// Memory: every shape is the caller's own contiguous array of 3m doubles, vertex-major
// (x0, y0, z0, x1, ...; a shellspace::Positions' data() is exactly that). Vertex v's
// Ceres parameter block is the 3 doubles at pointer + 3 v. A variable shape's arrays
// must outlive the problem; a data shape (see ShapeVariables) is read only while the
// terms are added (its values are copied into the cost functions) and never again.
//
// Energy: W[s, s~] = W_mem + eta W_bend as in shellspace/elastic_energy.h (units and
// conventions: shellspace/material.h, docs/energies.md). A face contributes
// 4 residuals (membrane), an interior edge ("hinge", topology.hinges) 1 residual
// (bending). Without loss functions the Ceres cost (1/2 sum r^2) of the added blocks is
// exactly weight * W restricted to the chosen elements.
//
// What these functions do to the problem: they add residual blocks, and a parameter
// block for every vertex of a variable shape that the chosen elements touch and that
// the problem does not have yet (recorded in the returned terms). They never change
// the state (constant, manifold, bounds) of parameter blocks that already exist, and
// they keep no state of their own: nothing global, no caches. Building or evaluating
// terms of different problems from different threads is safe; one problem is not
// thread-safe (a Ceres rule).
//
// Complexity: adding is O(number of chosen elements); evaluating is one residual
// block evaluation per element (no Jacobians); removing is O(size of the problem)
// unless the problem was made with Problem::Options::enable_fast_removal = true
// (recommended when terms are removed often).
#ifndef SHELLSPACE_EMBEDDING_H_
#define SHELLSPACE_EMBEDDING_H_

#include <optional>
#include <vector>

#include <ceres/loss_function.h>
#include <ceres/problem.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/material.h"
#include "shellspace/path_energy.h"
#include "shellspace/topology.h"

namespace shellspace {

// Which of the two shapes of W[s, s~] are variables of the problem. A data shape
// does not appear in the problem at all (no parameter blocks); its rest quantities
// (membrane frame and area, dihedral angles, hinge stiffnesses) are computed once.
enum class ShapeVariables {
  kDeformed,    // s~ varies, s is data (the usual regularizer: W[rest, x])
  kUndeformed,  // s varies, s~ is data
  kBoth,        // both vary
};

// A subset of the elements of a topology: face indices (rows of topology.faces) and
// hinge indices (entries of topology.hinges, i.e. interior edges).
struct ElementSubset {
  std::vector<int> faces;   // face indices, increasing
  std::vector<int> hinges;  // hinge indices, increasing
};

// The faces and hinges with at least one vertex in `vertices` (a mask of
// topology.num_vertices entries), in index order: the elements whose energy changes
// when those vertices move. O(faces + hinges). Throws shellspace::Error on a mask of
// the wrong size.
ElementSubset ElementsTouchingVertices(const Topology& topology, const std::vector<bool>& vertices);

// What AddElasticTerms adds.
struct ElasticTermsOptions {
  // Multiplies the whole energy: the blocks' cost is weight * W (weight > 0).
  double weight = 1.0;
  ShapeVariables variables = ShapeVariables::kBoth;  // which shapes vary
  bool membrane = true;  // add the membrane blocks (one per chosen face)
  bool bending = true;   // add the bending blocks (one per chosen hinge; none if eta = 0)
  // The elements to add; std::nullopt (the default) means all. Indices must be in
  // range and distinct; an empty list adds no block of that term.
  std::optional<std::vector<int>> faces;
  std::optional<std::vector<int>> hinges;  // as `faces`, indices into topology.hinges
  // Loss function applied to every membrane block (nullptr: plain squares).
  // Ownership follows the problem's Problem::Options::loss_function_ownership, as for
  // Problem::AddResidualBlock: a problem that takes ownership deletes a shared loss
  // once, when its last block is removed or the problem is destroyed. A
  // ceres::LossFunctionWrapper here lets the caller reweight a term later (Reset it to
  // a ceres::ScaledLoss) without touching the blocks.
  ceres::LossFunction* membrane_loss = nullptr;
  ceres::LossFunction* bending_loss = nullptr;  // as membrane_loss, for every bending block
};

// What one AddElasticTerms call added.
struct ElasticTerms {
  // blocks.membrane[i] is the block of face faces[i]; blocks.bending[i] the block of
  // hinge hinges[i]. Remove or evaluate them individually with the ceres::Problem API.
  ElasticEnergyBlocks blocks;
  std::vector<int> faces;   // the face of each membrane block
  std::vector<int> hinges;  // the hinge of each bending block
  double weight = 1.0;      // ElasticTermsOptions::weight
  // Parameter blocks (vertex pointers) this call added to the problem; RemoveTerms
  // removes those that no remaining residual block uses.
  std::vector<double*> new_parameter_blocks;
};

// Adds options.weight * W[s, s~] over the chosen elements to `problem`. `undeformed`
// (s) and `deformed` (s~) point to 3 * topology.num_vertices doubles each. Throws
// shellspace::Error on a null pointer, an invalid material, weight <= 0, or a face or
// hinge index that is out of range or repeated; nothing is added then.
ElasticTerms AddElasticTerms(ceres::Problem* problem, const Topology& topology, double* undeformed,
                             double* deformed, const Material& material,
                             const ElasticTermsOptions& options = ElasticTermsOptions());

// The energy of the terms at the current values of the parameter arrays.
struct ElasticTermsValue {
  // W over the chosen elements: the blocks' cost without loss functions, divided by
  // the weight (bending is eta * W_bend). With all elements this equals
  // ElasticEnergy(topology, s, s~, material) up to rounding.
  EnergySplit energy;
  // What Ceres minimizes for these blocks: weight and loss functions applied.
  EnergySplit cost;
};
// +infinity where a deformed triangle is degenerate (the membrane barrier).
ElasticTermsValue EvaluateElasticTerms(const ceres::Problem& problem, const ElasticTerms& terms);

// Removes the terms' residual blocks and the parameter blocks the terms added that no
// remaining residual block uses, which restores the problem to what it was before
// AddElasticTerms (same residual and parameter blocks, same cost). With several calls
// that share shapes, remove the last added first (a later call reuses the vertex
// blocks an earlier one added, and only the earlier one removes them). `terms` must
// not be used afterwards.
void RemoveTerms(ceres::Problem* problem, const ElasticTerms& terms);

// What AddPathTerms adds.
struct PathTermsOptions {
  // variable[k]: shape k is a variable (K + 1 entries). Empty (the default): the inner
  // shapes vary and s_0, s_K are data, as in geodesic interpolation. Every step needs
  // at least one variable shape.
  std::vector<bool> variable;
  bool membrane = true;  // add the membrane blocks of every step
  bool bending = true;   // add the bending blocks of every step (none if eta = 0)
  // Elements and loss functions, the same for every step (see ElasticTermsOptions).
  std::optional<std::vector<int>> faces;
  std::optional<std::vector<int>> hinges;        // see ElasticTermsOptions::hinges
  ceres::LossFunction* membrane_loss = nullptr;  // see ElasticTermsOptions::membrane_loss
  ceres::LossFunction* bending_loss = nullptr;   // see ElasticTermsOptions::bending_loss
};

// What one AddPathTerms call added: steps[k - 1] holds the blocks of K W[s_{k-1}, s_k]
// (weight K, so the total cost is the path energy E).
struct PathTerms {
  std::vector<ElasticTerms> steps;  // K entries, step k at k - 1
};

// Adds the path energy E = K sum_{k=1..K} W[s_{k-1}, s_k] of the K + 1 >= 2 shapes
// `shapes` (each 3m doubles) over the chosen elements. Unlike AddPathEnergy
// (path_energy.h), which sets up the interpolation problem on a shellspace::Path
// (gauge, fixed vertices, s_K held constant), this only adds residual blocks: the
// caller fixes the gauge, e.g. with their own data terms or gauge.h. Throws
// shellspace::Error as AddElasticTerms, on fewer than 2 shapes, on a `variable` mask of
// the wrong size and on a step between two data shapes (its energy is a constant).
PathTerms AddPathTerms(ceres::Problem* problem, const Topology& topology,
                       const std::vector<double*>& shapes, const Material& material,
                       const PathTermsOptions& options = PathTermsOptions());

// E, the discrete length sum_k sqrt(W_k) and the per-step W_k (summed over the chosen
// elements, without loss functions) from the blocks, at the current values; with all
// elements this equals EvaluatePathEnergy on the same shapes up to rounding.
PathEnergySummary EvaluatePathTerms(const ceres::Problem& problem, const PathTerms& terms);

// Removes all steps' blocks as RemoveTerms does (restores the problem).
void RemoveTerms(ceres::Problem* problem, const PathTerms& terms);

}  // namespace shellspace

#endif  // SHELLSPACE_EMBEDDING_H_
