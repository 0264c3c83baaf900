// shellspace/element_derivatives.h
//
// Exact second derivatives of one residual block by nested Jets: for a functor with
// kNumBlocks parameter blocks of 3 doubles (the form of every shellspace functor),
// evaluates the block's cost c = 1/2 |r|^2, its gradient and its full Hessian
//     Hess c = J^T J + sum_i r_i Hess r_i
// with Jet<Jet<double, N>, N>, N = 3 kNumBlocks. The functor is the single source
// of truth: no derivative is written by hand or approximated by differences.
// Unknowns are ordered block by block as passed.
#ifndef SHELLSPACE_ELEMENT_DERIVATIVES_H_
#define SHELLSPACE_ELEMENT_DERIVATIVES_H_

#include <array>
#include <utility>

#include <Eigen/Core>
#include <ceres/jet.h>

namespace shellspace {

template <int kNumBlocks>
struct ElementDerivatives {
  static constexpr int kSize = 3 * kNumBlocks;
  bool ok = false;  // the functor returned true
  double cost = 0.0;
  Eigen::Matrix<double, kSize, 1> gradient;
  Eigen::Matrix<double, kSize, kSize> hessian;
};

namespace internal {

template <typename Functor, typename T, size_t... I>
bool CallWithBlocks(const Functor& functor, const T* x, T* residuals, std::index_sequence<I...>) {
  return functor((x + 3 * I)..., residuals);
}

}  // namespace internal

// blocks[b] points to the 3 doubles of parameter block b.
template <int kNumResiduals, int kNumBlocks, typename Functor>
ElementDerivatives<kNumBlocks> ComputeElementDerivatives(const Functor& functor,
                                                         const std::array<const double*, kNumBlocks>& blocks) {
  constexpr int N = 3 * kNumBlocks;
  using Inner = ceres::Jet<double, N>;
  using Outer = ceres::Jet<Inner, N>;
  std::array<Outer, N> x;
  for (int b = 0; b < kNumBlocks; ++b) {
    for (int c = 0; c < 3; ++c) {
      const int k = 3 * b + c;
      x[k] = Outer(Inner(blocks[b][c], k), k);
    }
  }
  std::array<Outer, kNumResiduals> r;
  ElementDerivatives<kNumBlocks> out;
  out.ok = internal::CallWithBlocks(functor, x.data(), r.data(), std::make_index_sequence<kNumBlocks>());
  if (!out.ok) return out;
  // c = 1/2 |r|^2 in nested Jets: c.a.a is the cost, c.a.v the gradient and c.v[k].v
  // the k-th row of the Hessian.
  Outer cost = Outer(Inner(0.0));
  for (int i = 0; i < kNumResiduals; ++i) cost += r[i] * r[i];
  cost *= Outer(Inner(0.5));
  out.cost = cost.a.a;
  out.gradient = cost.a.v;
  for (int k = 0; k < N; ++k) out.hessian.row(k) = cost.v[k].v.transpose();
  return out;
}

}  // namespace shellspace

#endif  // SHELLSPACE_ELEMENT_DERIVATIVES_H_
