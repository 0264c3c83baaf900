// Internal: one element's energy, gradient and Hessian for the path energy's
// Newton method, from the hand-derived reference (reference.h) or from the Ceres
// functors' nested Jets (element_derivatives.h), and the Gauss-Newton model of one
// element from its functor's residuals.
//
// Local order: the undeformed vertices x (the shape s_{k-1}), then the deformed ones y
// (s_k), 3 coordinates each; the Hessian is column-major. Membrane elements carry the
// material's mu and lambda, hinge elements are unweighted (W_e, the caller applies the
// bending weight). Cost: O(1) per element, the autodiff source a few times the
// hand-derived one.
#ifndef SHELLSPACE_SRC_DERIVATIVES_ELEMENT_EVALUATION_H_
#define SHELLSPACE_SRC_DERIVATIVES_ELEMENT_EVALUATION_H_

#include <Eigen/Core>

#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/reference.h"

namespace shellspace {
namespace internal {

template <int kNumVertices>
struct Element {
  static constexpr int kSize = 6 * kNumVertices;
  double energy = 0.0;
  Eigen::Matrix<double, kSize, 1> gradient;
  Eigen::Matrix<double, kSize, kSize> hessian;
};

// `order`: what is computed (kValue: the energy; kGradient: and the gradient;
// kHessian: and the Hessian). The autodiff source computes the Hessian for kGradient too.
// `variables`: with respect to which shapes (the hand-derived source only; autodiff
// computes both).
using reference::ElementOrder;
using reference::ElementVariables;

// False where the deformed triangle degenerates (the energy is then not finite).
bool EvaluateMembraneElement(HessianSource source, const Material& material, const double* const x[3],
                             const double* const y[3], ElementOrder order, Element<3>* out,
                             ElementVariables variables = ElementVariables::kBoth);
bool EvaluateHingeElement(HessianSource source, const double* const x[4], const double* const y[4],
                          ElementOrder order, Element<4>* out, ElementVariables variables = ElementVariables::kBoth);

// The Gauss-Newton model from the functor's residuals r and their Jacobian J
// (first-order Jets): energy 1/2 |r|^2, gradient J^T r, matrix J^T J (positive
// semi-definite).
bool GaussNewtonMembraneElement(const Material& material, const double* const x[3], const double* const y[3],
                                Element<3>* out);
bool GaussNewtonHingeElement(const double* const x[4], const double* const y[4], Element<4>* out);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_DERIVATIVES_ELEMENT_EVALUATION_H_
