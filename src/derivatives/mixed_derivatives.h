// Internal: the element kernels of the extrapolation system F(s_{k+1}) = d1 W[s_k,
// s_{k+1}] + d2 W[s_{k-1}, s_k] (calculus/extrapolation.cc): per triangle (membrane)
// and hinge (bending), the gradient d1 W of the element's energy and its mixed Hessian
// d1 d2 W, the constant term's gradient d2 W, and the metric at rest.
//
// Each element of W[s_k, s_{k+1}] is evaluated from the Ceres
// functors' own code (ComputeMembraneRest + MembraneResiduals is MembraneCost,
// DihedralAngle + HingeStiffness + HingeBendingResidual is HingeBendingCost) with
// Jets. Vertex 0 of the element is held constant in both shapes (translation
// invariance: its derivatives are minus the sum of the others'); vertex i > 0,
// coordinate c, is Jet variable 3 (i - 1) + c. The rest quantities of s_k are Jets
// over s_k's vertices, computed once per step; for the Jacobian they are promoted to
// nested Jets whose outer (s_{k+1}) part is zero.
//
// Conventions: an element's gradient has 3 kV entries (vertex-major, then x, y, z),
// its matrices (3 kV)^2 row-major, row i the undeformed vertex, column j the deformed
// one (kV = 3 for triangles, 4 for hinges). Every kernel returns false if a value is
// not finite (a degenerate element). Cost: per element, Jets of 6 (triangle) or 9
// (hinge) variables, nested (their square) for a mixed Hessian.
#ifndef SHELLSPACE_SRC_DERIVATIVES_MIXED_DERIVATIVES_H_
#define SHELLSPACE_SRC_DERIVATIVES_MIXED_DERIVATIVES_H_

#include <array>

#include <ceres/jet.h>

#include "shellspace/membrane_cost.h"

namespace shellspace {
namespace internal {

using MemInner = ceres::Jet<double, 6>;    // over the undeformed triangle s_k
using MemOuter = ceres::Jet<MemInner, 6>;  // over the deformed triangle s_{k+1}
using HingeInner = ceres::Jet<double, 9>;
using HingeOuter = ceres::Jet<HingeInner, 9>;

constexpr int kTriangleF = 9, kTriangleM = 81, kHingeF = 12, kHingeM = 144;

struct HingeRest {
  HingeInner angle, stiffness;
};

MembraneRest<MemInner> TriangleRest(const std::array<const double*, 3>& x);

HingeRest HingeRestOf(const std::array<const double*, 4>& x);

// The membrane element's d1 W (9) and, if m != nullptr, its mixed Hessian (81).
bool TriangleElement(const MembraneRest<MemInner>& rest, const std::array<const double*, 3>& y, double mu,
                     double lambda, double* f, double* m);

// The hinge element's d1 (eta W_e) (12) and, if m != nullptr, its mixed Hessian (144).
bool HingeElement(const HingeRest& rest, const std::array<const double*, 4>& y, double eta, double* f, double* m);

// The gradient of W[x, y] with respect to the deformed vertices y of one element (for
// the constant term d2 W[s_{k-1}, s_k]): rest data of x in double, y seeded as Jets.
bool TriangleDeformedGradient(const std::array<const double*, 3>& x, const std::array<const double*, 3>& y, double mu,
                              double lambda, double* f);

bool HingeDeformedGradient(const std::array<const double*, 4>& x, const std::array<const double*, 4>& y, double eta,
                           double* f);

// M at s_{k+1} = s_k for one element: -J^T J, J the Jacobian of the element's
// residuals (MembraneResiduals, HingeBendingResidual) with respect to the deformed
// vertices at the rest state y = x. There every residual vanishes, so J^T J is the
// element's Hessian of W[x, .] at x exactly (the metric, docs/energies.md),
// and d1 d2 W = -d2 d2 W on the diagonal: first-order Jets give M there.
bool TriangleMetric(const std::array<const double*, 3>& x, double mu, double lambda, double* m);

bool HingeMetric(const std::array<const double*, 4>& x, double eta, double* m);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_DERIVATIVES_MIXED_DERIVATIVES_H_
