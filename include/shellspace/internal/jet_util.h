// shellspace/internal/jet_util.h
//
// Internal (installed because the templated functors of membrane_cost.h and
// bending_cost.h include it; not part of the API).
// Small helpers for code templated on the scalar type, so that the same function
// serves double, ceres::Jet and nested Jets (Jet<Jet<double, N>, M>, used for second
// derivatives).
#ifndef SHELLSPACE_INTERNAL_JET_UTIL_H_
#define SHELLSPACE_INTERNAL_JET_UTIL_H_

#include <type_traits>

#include <ceres/jet.h>

namespace shellspace {
namespace internal {

// The plain double value of a scalar (the innermost .a of a nested Jet). Branches in
// templated code test this value, so that every Jet level takes the same branch.
inline double ScalarValue(double x) { return x; }
template <typename T, int N>
double ScalarValue(const ceres::Jet<T, N>& x) {
  return ScalarValue(x.a);
}

// A constant of scalar type T built from a double. T(v) does not compile for nested
// Jets (Jet's constructor from its scalar is explicit), so templated code that must
// serve Jet<Jet<double, N>, M> builds its constants with this.
template <typename T>
struct ConstantOf {
  static T Make(double v) { return T(v); }
};
template <typename T, int N>
struct ConstantOf<ceres::Jet<T, N>> {
  static ceres::Jet<T, N> Make(double v) { return ceres::Jet<T, N>(ConstantOf<T>::Make(v)); }
};
template <typename T>
inline T Constant(double v) {
  return ConstantOf<T>::Make(v);
}

// Converts precomputed data (double, or already T) to T.
template <typename T, typename R>
inline T Promote(const R& v) {
  if constexpr (std::is_same_v<T, R>) {
    return v;
  } else {
    return Constant<T>(v);
  }
}

// 3-vectors as raw pointers to T[3] (Ceres parameter blocks).
template <typename T>
inline void Sub3(const T* a, const T* b, T* out) {
  out[0] = a[0] - b[0];
  out[1] = a[1] - b[1];
  out[2] = a[2] - b[2];
}
template <typename T>
inline T Dot3(const T* a, const T* b) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
template <typename T>
inline void Cross3(const T* a, const T* b, T* out) {
  out[0] = a[1] * b[2] - a[2] * b[1];
  out[1] = a[2] * b[0] - a[0] * b[2];
  out[2] = a[0] * b[1] - a[1] * b[0];
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_INTERNAL_JET_UTIL_H_
