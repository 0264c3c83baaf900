// Internal: the pieces the extrapolation step's solvers share: norms of F over the
// free vertices, the reduction of F and the prolongation of a step by the vertex DOFs
// (shellspace/gauge.h's VertexDofs: P, Q their bases), the check that the reduced
// equations determine F = 0, and F's rounding floor.
//
// Conventions: F and y per vertex (3m); `fixed` empty or one flag per vertex; reduced
// vectors in the DOFs' order. Cost: linear in the mesh, except GaugeEquivalence (an
// SVD of 6 columns per connected component).
#ifndef SHELLSPACE_SRC_SOLVERS_REDUCED_SYSTEM_H_
#define SHELLSPACE_SRC_SOLVERS_REDUCED_SYSTEM_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "model/system_evaluator.h"
#include "shellspace/extrapolation.h"
#include "shellspace/gauge.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {
namespace internal {

bool IsFixed(const std::vector<bool>& fixed, int v);

// |F|_inf over the coordinates of the non-fixed vertices.
double ResidualNorm(const Eigen::VectorXd& f, const std::vector<bool>& fixed);

// 1/2 |F|^2 over the same coordinates (the merit function of the line search).
double Merit(const Eigen::VectorXd& f, const std::vector<bool>& fixed);

std::string Format(const char* format, double value);

// -Q^T F for the DOFs `rows` (Q their bases).
Eigen::VectorXd NegativeReducedResidual(const VertexDofs& rows, const Eigen::VectorXd& f);

// How well Q^T F = 0 determines F = 0, for Q = `dofs` (the coordinates kept as
// equations; fixed vertices have none). F is orthogonal to the rigid motions at s_k
// that vanish on the fixed vertices, k of them per component, and the gauge drops k
// coordinates per component; Q^T F = 0 implies F = 0 iff G = N^T D is non-singular,
// N the k rigid fields restricted to the free coordinates, D the dropped coordinate
// directions. Returns min over components of sigma_min(G) / sigma_max(G) (1 where
// nothing is dropped; 0 if the counts differ), rotations scaled by the component size.
double GaugeEquivalence(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                        const VertexDofs& dofs);

// Makes `trial` (F evaluated there) the iterate y, records its residual in the report
// and returns whether it meets report->tolerance (then the report says converged).
bool AcceptIterate(const SystemEvaluator& evaluator, const std::vector<bool>& fixed, Positions* trial, Positions* y,
                   ExtrapolationReport* report);

// The change of F from rounding s_{k+1} to double (solvers/rounding_floor.h's
// UnknownRoundingFloor, M the Jacobian, over the rows of the non-fixed vertices).
// O(number of blocks).
double RoundingFloor(const SystemEvaluator& evaluator, const double* y, const std::vector<bool>& fixed);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SOLVERS_REDUCED_SYSTEM_H_
