#include "model/system_evaluator.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"
#include "derivatives/element_evaluation.h"

namespace shellspace {
namespace internal {
namespace {

// The element's M = d1 d2 W (kV vertices): rows the undeformed vertices, columns the
// deformed ones, row-major, from the undeformed-deformed block of its Hessian (local
// order x then y), times `scale`. False if not finite.
template <int kSize>
bool CopyMixedBlock(const Eigen::Matrix<double, kSize, kSize>& hessian, double scale, double* m) {
  constexpr int kHalf = kSize / 2;
  for (int i = 0; i < kHalf; ++i)
    for (int j = 0; j < kHalf; ++j) m[kHalf * i + j] = scale * hessian(i, kHalf + j);
  return std::all_of(m, m + kHalf * kHalf, [](double v) { return std::isfinite(v); });
}

}  // namespace

void SystemEvaluator::SetStep(const Positions& previous, const Positions& current) {
  const auto start = Clock::now();
  current_ = current;
  const auto& triangles = structure_->graph().triangles();
  const auto& hinges = structure_->graph().hinges();
  triangle_rest_.resize(triangles.size());
  hinge_rest_.resize(hinges.size());
  auto x = [&previous](int v) { return previous.data() + 3 * v; };
  auto y = [&current](int v) { return current.data() + 3 * v; };
  std::vector<int> ok(num_threads_, 1);
  ParallelFor(num_threads_, static_cast<int>(triangles.size()), [&](int thread, int begin, int end) {
    for (int e = begin; e < end; ++e) {
      const auto& t = triangles[e];
      triangle_rest_[e] = TriangleRest({y(t[0]), y(t[1]), y(t[2])});
      const bool good = std::isfinite(triangle_rest_[e].l22.a) && triangle_rest_[e].area.a > 0.0 &&
                        TriangleDeformedGradient({x(t[0]), x(t[1]), x(t[2])}, {y(t[0]), y(t[1]), y(t[2])}, material_.mu,
                                                 material_.lambda, element_f_.data() + kTriangleF * e);
      ok[thread] = ok[thread] && good;
    }
  });
  ParallelFor(num_threads_, static_cast<int>(hinges.size()), [&](int thread, int begin, int end) {
    for (int e = begin; e < end; ++e) {
      const auto& h = hinges[e];
      hinge_rest_[e] = HingeRestOf({y(h[0]), y(h[1]), y(h[2]), y(h[3])});
      const bool good = HingeDeformedGradient(
          {x(h[0]), x(h[1]), x(h[2]), x(h[3])}, {y(h[0]), y(h[1]), y(h[2]), y(h[3])}, material_.bending_weight,
          element_f_.data() + structure_->hinge_f_base() + kHingeF * static_cast<std::size_t>(e));
      ok[thread] = ok[thread] && good;
    }
  });
  if (!std::all_of(ok.begin(), ok.end(), [](int v) { return v != 0; }))
    throw Error("extrapolation: W[s_{k-1}, s_k] is not finite (degenerate triangle in s_{k-1} or s_k)");
  structure_->GatherResidual(num_threads_, Eigen::VectorXd::Zero(residual_.size()), element_f_, &constant_);
  seconds_ += SecondsSince(start);
}

bool SystemEvaluator::Evaluate(const double* y, bool jacobian) {
  const auto start = Clock::now();
  if (jacobian && element_m_.size() != structure_->element_m_size()) {
    element_m_.resize(structure_->element_m_size());
    blocks_.resize(9 * static_cast<std::size_t>(structure_->num_blocks()));
  }
  const auto& triangles = structure_->graph().triangles();
  const auto& hinges = structure_->graph().hinges();
  auto p = [y](int v) { return y + 3 * v; };
  auto x = [this](int v) { return current_.data() + 3 * v; };
  const bool hand_derived = jacobian_source_ == HessianSource::kHandDerived;
  std::vector<int> ok(num_threads_, 1);
  ParallelFor(num_threads_, static_cast<int>(triangles.size()), [&](int thread, int begin, int end) {
    Element<3> triangle;
    bool good = true;
    for (int e = begin; e < end && good; ++e) {
      const auto& t = triangles[e];
      double* m = jacobian ? element_m_.data() + kTriangleM * static_cast<std::size_t>(e) : nullptr;
      good = TriangleElement(triangle_rest_[e], {p(t[0]), p(t[1]), p(t[2])}, material_.mu, material_.lambda,
                             element_f_.data() + kTriangleF * e, hand_derived ? nullptr : m);
      if (good && m && hand_derived) {
        const double* const xs[3] = {x(t[0]), x(t[1]), x(t[2])};
        const double* const ys[3] = {p(t[0]), p(t[1]), p(t[2])};
        good = EvaluateMembraneElement(HessianSource::kHandDerived, material_, xs, ys, ElementOrder::kHessian,
                                       &triangle) &&
               CopyMixedBlock(triangle.hessian, 1.0, m);
      }
    }
    ok[thread] = ok[thread] && good;
  });
  ParallelFor(num_threads_, static_cast<int>(hinges.size()), [&](int thread, int begin, int end) {
    Element<4> hinge;
    bool good = true;
    for (int e = begin; e < end && good; ++e) {
      const auto& h = hinges[e];
      double* m =
          jacobian ? element_m_.data() + structure_->hinge_m_base() + kHingeM * static_cast<std::size_t>(e) : nullptr;
      good = HingeElement(hinge_rest_[e], {p(h[0]), p(h[1]), p(h[2]), p(h[3])}, material_.bending_weight,
                          element_f_.data() + structure_->hinge_f_base() + kHingeF * static_cast<std::size_t>(e),
                          hand_derived ? nullptr : m);
      if (good && m && hand_derived) {
        const double* const xs[4] = {x(h[0]), x(h[1]), x(h[2]), x(h[3])};
        const double* const ys[4] = {p(h[0]), p(h[1]), p(h[2]), p(h[3])};
        good = EvaluateHingeElement(HessianSource::kHandDerived, xs, ys, ElementOrder::kHessian, &hinge) &&
               CopyMixedBlock(hinge.hessian, material_.bending_weight, m);
      }
    }
    ok[thread] = ok[thread] && good;
  });
  const bool good = std::all_of(ok.begin(), ok.end(), [](int v) { return v != 0; });
  if (good) {
    structure_->GatherResidual(num_threads_, constant_, element_f_, &residual_);
    if (jacobian) {
      std::fill(blocks_.begin(), blocks_.end(), 0.0);
      structure_->AddElementBlocks(
          partition_, [this](int, std::size_t e, double*) { return element_m_.data() + kTriangleM * e; },
          [this](int, std::size_t e, double*) { return element_m_.data() + structure_->hinge_m_base() + kHingeM * e; },
          &blocks_);
    }
  }
  seconds_ += SecondsSince(start);
  return good;
}

bool SystemEvaluator::EvaluateJacobianAtRest(const Positions& shape) {
  const auto start = Clock::now();
  const SystemStructure& s = *structure_;
  blocks_.assign(9 * static_cast<std::size_t>(s.num_blocks()), 0.0);
  auto p = [&shape](int v) { return shape.data() + 3 * v; };
  std::vector<int> ok(num_threads_, 1);
  s.AddElementBlocks(
      partition_,
      [&](int t, std::size_t e, double* buffer) {
        const auto& v = s.graph().triangles()[e];
        ok[t] &= TriangleMetric({p(v[0]), p(v[1]), p(v[2])}, material_.mu, material_.lambda, buffer);
        return buffer;
      },
      [&](int t, std::size_t e, double* buffer) {
        const auto& v = s.graph().hinges()[e];
        ok[t] &= HingeMetric({p(v[0]), p(v[1]), p(v[2]), p(v[3])}, material_.bending_weight, buffer);
        return buffer;
      },
      &blocks_);
  seconds_ += SecondsSince(start);
  return std::all_of(ok.begin(), ok.end(), [](int v) { return v != 0; });
}

}  // namespace internal
}  // namespace shellspace
