// Internal: the evaluation of the extrapolation system F(y) = d1 W[s_k, y] + d2 W[s_{k-1},
// s_k] and of its Jacobian M(y) = d1 d2 W[s_k, y] in SystemStructure's blocks, for one
// step s_{k-1}, s_k (SetStep), on the caller's threads.
//
// Conventions: y is m x 3 row-major (3m doubles, like Positions); F is per vertex
// (3m); the Jacobian's blocks as in model/system_structure.h. Results are bitwise the
// same for any number of threads. Cost: one pass of the element kernels
// (derivatives/mixed_derivatives.h) per evaluation; with the Jacobian also the
// hand-derived element Hessians (derivatives/element_evaluation.h) or nested Jets.
#ifndef SHELLSPACE_SRC_MODEL_SYSTEM_EVALUATOR_H_
#define SHELLSPACE_SRC_MODEL_SYSTEM_EVALUATOR_H_

#include <algorithm>
#include <vector>

#include <Eigen/Core>

#include "derivatives/mixed_derivatives.h"
#include "model/element_graph.h"
#include "model/system_structure.h"
#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/types.h"

namespace shellspace {
namespace internal {

// Evaluates F and the blocks of its Jacobian for one step. Owns the element results.
class SystemEvaluator {
 public:
  // The Jacobian's blocks are added owner-computes by max(1, min(num_threads, m / 128))
  // threads (at least 128 vertices a thread); everything else runs on num_threads.
  // `jacobian_source`: where the Jacobian's element blocks come from (F always comes
  // from the functors' Jets): the hand-derived reference's element Hessians (their
  // undeformed-deformed block), several times cheaper than the nested Jets of
  // kAutodiff; both agree to rounding.
  SystemEvaluator(const SystemStructure* structure, const Material& material, int num_threads,
                  HessianSource jacobian_source = HessianSource::kHandDerived)
      : structure_(structure),
        material_(material),
        num_threads_(std::max(1, num_threads)),
        jacobian_source_(jacobian_source),
        partition_(PartitionElements(structure->graph(), std::min(num_threads_, structure->num_vertices() / 128),
                                     ElementListOrder::kAsListed)) {
    element_f_.resize(structure->element_f_size());
    residual_.resize(3 * structure->num_vertices());
    constant_.resize(3 * structure->num_vertices());
  }

  // A new step: rest data of s_k = current and the constant term d2 W[previous, current]
  // (the element gradients with respect to the deformed shape, gathered like F).
  void SetStep(const Positions& previous, const Positions& current);

  // F (and the Jacobian blocks if `jacobian`) at y (3m doubles); false if an element
  // is degenerate or gives non-finite values there.
  bool Evaluate(const double* y, bool jacobian);

  // The Jacobian blocks at s_{k+1} = `shape` = s_k (the shape of SetStep's
  // `current`): M(s_k) = -G_k, from the metric kernels (first-order Jets). Leaves the
  // residual unchanged. False if not finite.
  // Computed straight into the blocks by SystemStructure::AddElementBlocks (an element
  // straddling two threads is evaluated by both): no element buffer, which would be
  // large and paged in afresh on every step.
  bool EvaluateJacobianAtRest(const Positions& shape);

  const SystemStructure& structure() const { return *structure_; }
  const Eigen::VectorXd& residual() const { return residual_; }
  // Block b of M, 3 x 3 row-major: dF_a / dy_b for (a, b) = block b's row and column.
  const double* block(int b) const { return blocks_.data() + 9 * static_cast<std::size_t>(b); }
  const std::vector<double>& blocks() const { return blocks_; }
  bool has_jacobian() const { return !blocks_.empty(); }
  double seconds() const { return seconds_; }
  int num_threads() const { return num_threads_; }

 private:
  const SystemStructure* structure_;
  Material material_;
  int num_threads_;
  HessianSource jacobian_source_;
  Positions current_;  // s_k, for the hand-derived Jacobian
  ElementPartition partition_;  // of the Jacobian's blocks
  Eigen::VectorXd constant_, residual_;
  std::vector<MembraneRest<MemInner>> triangle_rest_;
  std::vector<HingeRest> hinge_rest_;
  std::vector<double> element_f_, element_m_, blocks_;
  double seconds_ = 0.0;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_MODEL_SYSTEM_EVALUATOR_H_
