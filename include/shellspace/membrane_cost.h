// shellspace/membrane_cost.h
//
// The nonlinear membrane energy of one triangle as Ceres cost functors.
//
// For an undeformed triangle (x0, x1, x2) with area A and a deformed triangle
// (y0, y1, y2), the membrane energy is A * Wd(G), G = g^{-1} g~ (first fundamental
// forms of the two triangles), with
//     Wd(G) = mu/2 tr G + lambda/4 det G - (mu/2 + lambda/4) log det G - mu - lambda/4.
// The functors evaluate it in the exact least-squares form of docs/energies.md: with the deformation gradient F = [e1~ e2~] U^{-1}
// (U^T U = g, U upper triangular) and S = F^T F, s = (S11 + S22)/2,
// p = (S11 - S22)/2, q = S12, d = det S, and phi(x) = x - 1 - log x,
//     A Wd = mu A (p^2 + q^2) / (s + sqrt d) + mu A phi(sqrt d) + lambda A / 4 phi(d)
// is the sum of the squares of four smooth residuals. They are scaled so that the
// Ceres cost (half the sum of squared residuals) equals weight * A * Wd exactly;
// weight is 1 for W[s, s~] and K for the path energy.
//
// All residuals and their Jets are finite at the rest state (G = I, where every
// residual is zero) and for any non-degenerate deformed triangle. A deformed triangle
// that degenerates (det G -> 0) drives the energy to +infinity: a barrier, which
// Ceres treats as a failed step.
//
// Functors (use with ceres::AutoDiffCostFunction, 4 residuals, blocks of 3):
//   MembraneCost      (x0, x1, x2, y0, y1, y2): either shape can be a variable.
//   MembraneCostRest  (y0, y1, y2): undeformed triangle fixed, rest data precomputed.
#ifndef SHELLSPACE_MEMBRANE_COST_H_
#define SHELLSPACE_MEMBRANE_COST_H_

#include <algorithm>
#include <cmath>

#include <ceres/autodiff_cost_function.h>
#include <ceres/jet.h>

#include "shellspace/jet_util.h"

namespace shellspace {

// Rest data of an undeformed triangle: L = U^{-1} (upper triangular, U^T U = g with
// g the Gram matrix of the edges e1 = x1 - x0, e2 = x2 - x0) and the area.
template <typename T>
struct MembraneRest {
  T l11, l12, l22;
  T area;
};

template <typename T>
MembraneRest<T> ComputeMembraneRest(const T* x0, const T* x1, const T* x2) {
  using std::sqrt;
  T e1[3], e2[3], n[3];
  internal::Sub3(x1, x0, e1);
  internal::Sub3(x2, x0, e2);
  internal::Cross3(e1, e2, n);
  const T len1 = sqrt(internal::Dot3(e1, e1));
  const T twice_area = sqrt(internal::Dot3(n, n));
  // U = [[|e1|, e1.e2 / |e1|], [0, 2A / |e1|]], L = U^{-1}.
  MembraneRest<T> rest;
  rest.l11 = internal::Constant<T>(1.0) / len1;
  rest.l22 = len1 / twice_area;
  rest.l12 = -internal::Dot3(e1, e2) / (len1 * twice_area);
  rest.area = internal::Constant<T>(0.5) * twice_area;
  return rest;
}

// rho(x) = sign(x - 1) sqrt(x - 1 - log x), smooth at x = 1 (rho(1 + t) = t / sqrt 2
// + O(t^2)). Near x = 1 it is evaluated through the series of phi(1 + t) / t^2, so
// that Jets stay finite at the rest state.
template <typename T>
T MembraneRho(const T& x) {
  using std::log;
  using std::sqrt;
  const T t = x - internal::Constant<T>(1.0);
  const double tv = internal::ScalarValue(t);
  if (std::abs(tv) < 0.05) {
    // phi(1 + t) / t^2 = sum_{n >= 2} (-1)^n t^(n-2) / n, by Horner up to n = 18 at
    // most (|t| near 0.05: the truncation error is below 0.05^17 / 19, far under the
    // rounding of the leading 1/2), or to the first n whose omitted term t^(n-1) is
    // below 1e-17, plus two (so that the first and second derivatives of the omitted
    // terms, ~t^(n-2) and ~t^(n-3), are that small too). Strains of 1e-3 take n = 9
    // instead of 18: the Horner loop was half of a membrane element's gradient.
    int top = 2;
    for (double power = std::abs(tv); top < 18 && power >= 1e-17; power *= std::abs(tv)) ++top;
    top = std::min(18, top + 2);
    T series = internal::Constant<T>((top % 2 == 0 ? 1.0 : -1.0) / top);
    for (int n = top - 1; n >= 2; --n) {
      series = internal::Constant<T>((n % 2 == 0 ? 1.0 : -1.0) / n) + t * series;
    }
    return t * sqrt(series);
  }
  const T phi = t - log(x);
  return tv > 0 ? sqrt(phi) : -sqrt(phi);
}

// The four scaled residuals of the deformed triangle (y0, y1, y2) against `rest`
// (rest data of type T, or double when precomputed): 1/2 |r|^2 = weight * A * Wd(G).
// The deformed vertices are of type T too, or double where only the rest data vary
// (the derivative with respect to the undeformed triangle at a fixed deformed one):
// the deformed edges and normal are then computed in double, with the same values.
// Returns false if a residual is not finite (degenerate triangle).
template <typename T, typename R, typename Y>
bool MembraneResiduals(const MembraneRest<R>& rest, const Y* y0, const Y* y1, const Y* y2,
                       double mu, double lambda, double weight, T* residuals) {
  using internal::Constant;
  using std::sqrt;
  static_assert(std::is_same_v<Y, T> || std::is_same_v<Y, double>, "deformed vertices: T or double");
  const T l11 = internal::Promote<T>(rest.l11);
  const T l12 = internal::Promote<T>(rest.l12);
  const T l22 = internal::Promote<T>(rest.l22);
  const T area = internal::Promote<T>(rest.area);
  T f1[3], f2[3];
  Y e1[3], e2[3], n[3];
  internal::Sub3(y1, y0, e1);
  internal::Sub3(y2, y0, e2);
  // Columns of the deformation gradient F = [e1~ e2~] L.
  for (int c = 0; c < 3; ++c) {
    f1[c] = e1[c] * l11;
    f2[c] = e1[c] * l12 + e2[c] * l22;
  }
  const T s11 = internal::Dot3(f1, f1);
  const T s22 = internal::Dot3(f2, f2);
  const T s12 = internal::Dot3(f1, f2);
  const T s = Constant<T>(0.5) * (s11 + s22);
  const T p = Constant<T>(0.5) * (s11 - s22);
  // sqrt(det S) = |f1 x f2| = deformed area / undeformed area, without the
  // cancellation of S11 S22 - S12^2.
  internal::Cross3(e1, e2, n);
  const T sqrt_d = internal::Promote<T>(Y(sqrt(internal::Dot3(n, n)))) / (Constant<T>(2.0) * area);
  const T k = sqrt(Constant<T>(2.0 * weight) * area);  // sqrt(2 weight A)
  const T shear = k * sqrt(Constant<T>(mu) / (s + sqrt_d));
  residuals[0] = shear * p;
  residuals[1] = shear * s12;
  residuals[2] = k * Constant<T>(std::sqrt(mu)) * MembraneRho(sqrt_d);
  residuals[3] = k * Constant<T>(0.5 * std::sqrt(lambda)) * MembraneRho(sqrt_d * sqrt_d);
  for (int i = 0; i < 4; ++i) {
    if (!std::isfinite(internal::ScalarValue(residuals[i]))) return false;
  }
  return true;
}

// Membrane residuals over the undeformed and the deformed triangle.
class MembraneCost {
 public:
  static constexpr int kNumResiduals = 4;

  MembraneCost(double mu, double lambda, double weight = 1.0)
      : mu_(mu), lambda_(lambda), weight_(weight) {}

  template <typename T>
  bool operator()(const T* x0, const T* x1, const T* x2, const T* y0, const T* y1,
                  const T* y2, T* residuals) const {
    const MembraneRest<T> rest = ComputeMembraneRest(x0, x1, x2);
    return MembraneResiduals(rest, y0, y1, y2, mu_, lambda_, weight_, residuals);
  }

  static ceres::CostFunction* Create(double mu, double lambda, double weight = 1.0) {
    return new ceres::AutoDiffCostFunction<MembraneCost, kNumResiduals, 3, 3, 3, 3, 3, 3>(
        new MembraneCost(mu, lambda, weight));
  }

 private:
  double mu_, lambda_, weight_;
};

// Membrane residuals over the deformed triangle only; the undeformed triangle is
// fixed and its rest data computed once.
class MembraneCostRest {
 public:
  static constexpr int kNumResiduals = 4;

  MembraneCostRest(const double* x0, const double* x1, const double* x2, double mu,
                   double lambda, double weight = 1.0)
      : rest_(ComputeMembraneRest(x0, x1, x2)), mu_(mu), lambda_(lambda), weight_(weight) {}

  template <typename T>
  bool operator()(const T* y0, const T* y1, const T* y2, T* residuals) const {
    return MembraneResiduals(rest_, y0, y1, y2, mu_, lambda_, weight_, residuals);
  }

  static ceres::CostFunction* Create(const double* x0, const double* x1, const double* x2,
                                     double mu, double lambda, double weight = 1.0) {
    return new ceres::AutoDiffCostFunction<MembraneCostRest, kNumResiduals, 3, 3, 3>(
        new MembraneCostRest(x0, x1, x2, mu, lambda, weight));
  }

 private:
  MembraneRest<double> rest_;
  double mu_, lambda_, weight_;
};

}  // namespace shellspace

#endif  // SHELLSPACE_MEMBRANE_COST_H_
