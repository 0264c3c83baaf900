#include "derivatives/element_evaluation.h"

#include <array>
#include <cmath>
#include <utility>

#include "shellspace/bending_cost.h"
#include "shellspace/element_derivatives.h"
#include "shellspace/membrane_cost.h"

namespace shellspace {
namespace internal {
namespace {

template <int kNumResiduals, int kNumBlocks, typename Functor>
bool GaussNewtonElement(const Functor& functor, const std::array<const double*, kNumBlocks>& blocks,
                        Element<kNumBlocks / 2>* out) {
  constexpr int N = 3 * kNumBlocks;
  using J = ceres::Jet<double, N>;
  std::array<J, N> x;
  for (int b = 0; b < kNumBlocks; ++b)
    for (int c = 0; c < 3; ++c) x[3 * b + c] = J(blocks[b][c], 3 * b + c);
  std::array<J, kNumResiduals> r;
  if (!CallWithBlocks(functor, x.data(), r.data(), std::make_index_sequence<kNumBlocks>())) return false;
  Eigen::Matrix<double, kNumResiduals, N> jacobian;
  Eigen::Matrix<double, kNumResiduals, 1> values;
  for (int i = 0; i < kNumResiduals; ++i) jacobian.row(i) = r[i].v.transpose(), values[i] = r[i].a;
  out->energy = 0.5 * values.squaredNorm();
  out->gradient = jacobian.transpose() * values;
  out->hessian = jacobian.transpose() * jacobian;
  return true;
}

}  // namespace

bool EvaluateMembraneElement(HessianSource source, const Material& m, const double* const x[3],
                             const double* const y[3], ElementOrder order, Element<3>* out,
                             ElementVariables variables) {
  if (source == HessianSource::kHandDerived) {
    Eigen::Vector3d xv[3], yv[3];
    for (int i = 0; i < 3; ++i) xv[i] = Eigen::Map<const Eigen::Vector3d>(x[i]), yv[i] = Eigen::Map<const Eigen::Vector3d>(y[i]);
    const reference::MembraneElement e = reference::MembraneTriangle(xv, yv, m.mu, m.lambda, order, variables);
    out->energy = e.energy;
    if (order != ElementOrder::kValue) out->gradient = e.gradient;
    if (order == ElementOrder::kHessian) out->hessian = e.hessian;
    return std::isfinite(e.energy);
  }
  const MembraneCost functor(m.mu, m.lambda);
  if (order == ElementOrder::kValue) {
    double r[4];
    if (!functor(x[0], x[1], x[2], y[0], y[1], y[2], r)) return false;
    out->energy = 0.5 * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
    return true;
  }
  const auto d = ComputeElementDerivatives<4, 6>(functor, {x[0], x[1], x[2], y[0], y[1], y[2]});
  out->energy = d.cost;
  out->gradient = d.gradient;
  out->hessian = d.hessian;
  return d.ok;
}

bool EvaluateHingeElement(HessianSource source, const double* const x[4], const double* const y[4],
                          ElementOrder order, Element<4>* out, ElementVariables variables) {
  if (source == HessianSource::kHandDerived) {
    Eigen::Vector3d xv[4], yv[4];
    for (int i = 0; i < 4; ++i) xv[i] = Eigen::Map<const Eigen::Vector3d>(x[i]), yv[i] = Eigen::Map<const Eigen::Vector3d>(y[i]);
    const reference::HingeElement e = reference::HingeBending(xv, yv, order, variables);
    out->energy = e.energy;
    if (order != ElementOrder::kValue) out->gradient = e.gradient;
    if (order == ElementOrder::kHessian) out->hessian = e.hessian;
    return std::isfinite(e.energy);
  }
  const HingeBendingCost functor(1.0);  // unweighted: 1/2 r^2 = W_e
  if (order == ElementOrder::kValue) {
    double r;
    if (!functor(x[0], x[1], x[2], x[3], y[0], y[1], y[2], y[3], &r)) return false;
    out->energy = 0.5 * r * r;
    return true;
  }
  const auto d = ComputeElementDerivatives<1, 8>(functor, {x[0], x[1], x[2], x[3], y[0], y[1], y[2], y[3]});
  out->energy = d.cost;
  out->gradient = d.gradient;
  out->hessian = d.hessian;
  return d.ok;
}

bool GaussNewtonMembraneElement(const Material& material, const double* const x[3], const double* const y[3],
                                Element<3>* out) {
  const MembraneCost membrane(material.mu, material.lambda);
  return GaussNewtonElement<4, 6>(membrane, {x[0], x[1], x[2], y[0], y[1], y[2]}, out);
}

bool GaussNewtonHingeElement(const double* const x[4], const double* const y[4], Element<4>* out) {
  const HingeBendingCost bending(1.0);
  return GaussNewtonElement<1, 8>(bending, {x[0], x[1], x[2], x[3], y[0], y[1], y[2], y[3]}, out);
}

}  // namespace internal
}  // namespace shellspace
