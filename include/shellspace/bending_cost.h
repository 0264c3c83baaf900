// shellspace/bending_cost.h
//
// The Discrete Shells hinge bending energy of one interior edge as Ceres cost
// functors.
//
// For a hinge (i, j, k, l) (edge (i, j), opposite vertices k and l; convention in
// shellspace/topology.h), undeformed positions x and deformed positions y:
//     W_e = 3 |e|^2 / (A_0 + A_1) * (theta(x) - theta(y))^2,
// with |e|, A_0, A_1 the undeformed edge length and areas of the two faces, and theta
// the signed dihedral angle (shellspace/reference.h states the sign convention),
// computed with atan2 of sine and cosine terms, never acos, so that its derivatives
// stay finite for hinges folded close to +-pi. The difference theta(x) - theta(y) is
// wrapped into (-pi, pi].
//
// The one residual is scaled so that the Ceres cost (half its square) equals
// weight * W_e; weight is eta for W[s, s~] and eta * K for the path energy.
//
// Functors (use with ceres::AutoDiffCostFunction, 1 residual, blocks of 3):
//   HingeBendingCost     (x_i, x_j, x_k, x_l, y_i, y_j, y_k, y_l)
//   HingeBendingCostRest (y_i, y_j, y_k, y_l): undeformed hinge fixed, its angle and
//                        stiffness precomputed.
#ifndef SHELLSPACE_BENDING_COST_H_
#define SHELLSPACE_BENDING_COST_H_

#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <ceres/jet.h>

#include "shellspace/internal/jet_util.h"

namespace shellspace {

// Signed dihedral angle of the hinge (xi, xj, xk, xl): with e = xj - xi,
// n0 = e x (xk - xi), n1 = (xl - xi) x e, theta = atan2((n0 x n1) . e / |e|, n0 . n1).
template <typename T>
T DihedralAngle(const T* xi, const T* xj, const T* xk, const T* xl) {
  using std::atan2;
  using std::sqrt;
  T e[3], a[3], b[3], n0[3], n1[3], m[3];
  internal::Sub3(xj, xi, e);
  internal::Sub3(xk, xi, a);
  internal::Sub3(xl, xi, b);
  internal::Cross3(e, a, n0);
  internal::Cross3(b, e, n1);
  internal::Cross3(n0, n1, m);
  const T sine = internal::Dot3(m, e) / sqrt(internal::Dot3(e, e));
  return atan2(sine, internal::Dot3(n0, n1));
}

// Hinge stiffness 3 |e|^2 / (A_0 + A_1) = 6 |e|^2 / (|n0| + |n1|).
template <typename T>
T HingeStiffness(const T* xi, const T* xj, const T* xk, const T* xl) {
  using std::sqrt;
  T e[3], a[3], b[3], n0[3], n1[3];
  internal::Sub3(xj, xi, e);
  internal::Sub3(xk, xi, a);
  internal::Sub3(xl, xi, b);
  internal::Cross3(e, a, n0);
  internal::Cross3(b, e, n1);
  return internal::Constant<T>(6.0) * internal::Dot3(e, e) /
         (sqrt(internal::Dot3(n0, n0)) + sqrt(internal::Dot3(n1, n1)));
}

// An angle difference wrapped into (-pi, pi].
template <typename T>
T WrapAngle(const T& angle) {
  const double v = internal::ScalarValue(angle);
  if (v > M_PI) return angle - internal::Constant<T>(2.0 * M_PI);
  if (v <= -M_PI) return angle + internal::Constant<T>(2.0 * M_PI);
  return angle;
}

// The scaled residual sqrt(2 weight stiffness) * wrap(theta_rest - theta(y)), with
// the rest angle and stiffness of type T or double, and the deformed vertices of type
// T or double (where only the rest data vary: theta(y) is then computed in double,
// equal to rounding: a Jet divides by multiplying with the reciprocal). Returns false
// if not finite.
template <typename T, typename R, typename Y>
bool HingeBendingResidual(const R& rest_angle, const R& rest_stiffness, const Y* yi,
                          const Y* yj, const Y* yk, const Y* yl, double weight,
                          T* residual) {
  using std::sqrt;
  static_assert(std::is_same_v<Y, T> || std::is_same_v<Y, double>, "deformed vertices: T or double");
  const T stiffness = internal::Promote<T>(rest_stiffness);
  const T difference = WrapAngle(internal::Promote<T>(rest_angle) -
                                 internal::Promote<T>(DihedralAngle(yi, yj, yk, yl)));
  residual[0] = sqrt(internal::Constant<T>(2.0 * weight) * stiffness) * difference;
  return std::isfinite(internal::ScalarValue(residual[0]));
}

// Bending residual over the undeformed and the deformed hinge.
class HingeBendingCost {
 public:
  static constexpr int kNumResiduals = 1;

  explicit HingeBendingCost(double weight) : weight_(weight) {}

  template <typename T>
  bool operator()(const T* xi, const T* xj, const T* xk, const T* xl, const T* yi,
                  const T* yj, const T* yk, const T* yl, T* residual) const {
    return HingeBendingResidual(DihedralAngle(xi, xj, xk, xl), HingeStiffness(xi, xj, xk, xl),
                                yi, yj, yk, yl, weight_, residual);
  }

  static ceres::CostFunction* Create(double weight) {
    return new ceres::AutoDiffCostFunction<HingeBendingCost, kNumResiduals, 3, 3, 3, 3, 3, 3,
                                           3, 3>(new HingeBendingCost(weight));
  }

 private:
  double weight_;
};

// Bending residual over the deformed hinge only; the undeformed hinge is fixed.
class HingeBendingCostRest {
 public:
  static constexpr int kNumResiduals = 1;

  HingeBendingCostRest(const double* xi, const double* xj, const double* xk, const double* xl,
                       double weight)
      : rest_angle_(DihedralAngle(xi, xj, xk, xl)),
        rest_stiffness_(HingeStiffness(xi, xj, xk, xl)),
        weight_(weight) {}

  template <typename T>
  bool operator()(const T* yi, const T* yj, const T* yk, const T* yl, T* residual) const {
    return HingeBendingResidual(rest_angle_, rest_stiffness_, yi, yj, yk, yl, weight_, residual);
  }

  static ceres::CostFunction* Create(const double* xi, const double* xj, const double* xk,
                                     const double* xl, double weight) {
    return new ceres::AutoDiffCostFunction<HingeBendingCostRest, kNumResiduals, 3, 3, 3, 3>(
        new HingeBendingCostRest(xi, xj, xk, xl, weight));
  }

  double rest_angle() const { return rest_angle_; }
  double rest_stiffness() const { return rest_stiffness_; }

 private:
  double rest_angle_, rest_stiffness_, weight_;
};

}  // namespace shellspace

#endif  // SHELLSPACE_BENDING_COST_H_
