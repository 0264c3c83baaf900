#include "derivatives/mixed_derivatives.h"

#include <cmath>

#include "shellspace/bending_cost.h"
#include "shellspace/membrane_cost.h"

namespace shellspace {
namespace internal {
namespace {

// flatten: inline the whole Jet arithmetic of an element kernel (GCC otherwise leaves
// the small Eigen kernels of the nested Jets as calls, several times slower). Not under the
// sanitizers, where inlining the instrumented nested Jets takes the compiler too long.
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_UNDEFINED__)
#define SHELLSPACE_FLATTEN
#else
#define SHELLSPACE_FLATTEN __attribute__((flatten))
#endif

// Seeds the vertices of one shape (kVertices vertices, 3 coordinates) as first-order
// Jets: vertex 0 constant, vertex i > 0 coordinate c variable 3 (i - 1) + c.
template <typename J, int kVertices>
void SeedVariables(const std::array<const double*, kVertices>& vertices, J (*x)[3]) {
  for (int c = 0; c < 3; ++c) x[0][c] = J(vertices[0][c]);
  for (int i = 1; i < kVertices; ++i)
    for (int c = 0; c < 3; ++c) x[i][c] = J(vertices[i][c], 3 * (i - 1) + c);
}

// Seeds y as nested Jets that vary in the outer (deformed) part only.
template <typename Outer, int kVertices>
void SeedDeformedOuter(const std::array<const double*, kVertices>& vertices, Outer (*y)[3]) {
  using Inner = decltype(Outer().a);
  for (int c = 0; c < 3; ++c) y[0][c] = Outer(Inner(vertices[0][c]));
  for (int i = 1; i < kVertices; ++i)
    for (int c = 0; c < 3; ++c) y[i][c] = Outer(Inner(vertices[i][c]), 3 * (i - 1) + c);
}

// The gradient of an element cost with respect to the kV vertices of the seeded shape
// (3 kV entries) from its reduced gradient over vertices 1.. (translation invariance:
// vertex 0's is minus the sum of the others'). False if not finite.
template <int kVertices, typename Vector>
bool ExpandGradient(const Vector& reduced, double* f) {
  bool finite = true;
  for (int r = 3; r < 3 * kVertices; ++r) {
    f[r] = reduced[r - 3];
    finite = finite && std::isfinite(f[r]);
  }
  for (int c = 0; c < 3; ++c) {
    double sum = 0.0;
    for (int i = 1; i < kVertices; ++i) sum += f[3 * i + c];
    f[c] = -sum;
  }
  return finite;
}

// Fills the rows and columns of vertex 0 of an element matrix (row-major (3 kV)^2)
// whose other entries are set: each row and each column sums to zero over the
// vertices (translation invariance in both arguments).
template <int kVertices>
void CompleteTranslationInvariance(double* m) {
  constexpr int n = 3 * kVertices;
  for (int r = 3; r < n; ++r)
    for (int c = 0; c < 3; ++c) {
      double sum = 0.0;
      for (int j = 1; j < kVertices; ++j) sum += m[r * n + 3 * j + c];
      m[r * n + c] = -sum;
    }
  for (int c = 0; c < 3; ++c)
    for (int col = 0; col < n; ++col) {
      double sum = 0.0;
      for (int i = 1; i < kVertices; ++i) sum += m[(3 * i + c) * n + col];
      m[c * n + col] = -sum;
    }
}

// m = -J^T J (row-major (3 kV)^2) for residual Jets r[0..count) over vertices 1..
// of the element; false if not finite.
template <int kVertices, typename J>
bool NegativeGaussNewton(const J* r, int count, double* m) {
  constexpr int n = 3 * kVertices;
  bool finite = true;
  for (int a = 3; a < n; ++a)
    for (int b = 3; b < n; ++b) {
      double sum = 0.0;
      for (int i = 0; i < count; ++i) sum += r[i].v[a - 3] * r[i].v[b - 3];
      m[a * n + b] = -sum;
      finite = finite && std::isfinite(sum);
    }
  CompleteTranslationInvariance<kVertices>(m);
  return finite;
}

// Gradient (undeformed) and mixed Hessian m(r, col) = d2 c / (dx_r dy_col), row-major
// (3 kV)^2, from the nested-Jet cost c.
template <int kVertices, typename Outer>
bool ExtractMixed(const Outer& cost, double* f, double* m) {
  constexpr int n = 3 * kVertices;
  bool finite = ExpandGradient<kVertices>(cost.a.v, f);
  for (int col = 3; col < n; ++col) {
    const auto& d = cost.v[col - 3].v;  // d/dy_col of the gradient over x
    for (int r = 3; r < n; ++r) {
      m[r * n + col] = d[r - 3];
      finite = finite && std::isfinite(d[r - 3]);
    }
  }
  CompleteTranslationInvariance<kVertices>(m);
  return finite;
}

}  // namespace

MembraneRest<MemInner> TriangleRest(const std::array<const double*, 3>& x) {
  MemInner jets[3][3];
  SeedVariables<MemInner, 3>(x, jets);
  return ComputeMembraneRest(jets[0], jets[1], jets[2]);
}

HingeRest HingeRestOf(const std::array<const double*, 4>& x) {
  HingeInner jets[4][3];
  SeedVariables<HingeInner, 4>(x, jets);
  return {DihedralAngle(jets[0], jets[1], jets[2], jets[3]), HingeStiffness(jets[0], jets[1], jets[2], jets[3])};
}

// The membrane element's d1 W (9) and, if m != nullptr, its mixed Hessian (81).
SHELLSPACE_FLATTEN bool TriangleElement(const MembraneRest<MemInner>& rest, const std::array<const double*, 3>& y,
                                        double mu, double lambda, double* f, double* m) {
  if (m == nullptr) {  // the deformed triangle in double (it does not vary)
    MemInner r[4];
    if (!MembraneResiduals(rest, y[0], y[1], y[2], mu, lambda, 1.0, r)) return false;
    const MemInner cost = Constant<MemInner>(0.5) * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
    return ExpandGradient<3>(cost.v, f);
  }
  const MembraneRest<MemOuter> outer_rest{MemOuter(rest.l11), MemOuter(rest.l12), MemOuter(rest.l22),
                                          MemOuter(rest.area)};
  MemOuter yj[3][3], r[4];
  SeedDeformedOuter<MemOuter, 3>(y, yj);
  if (!MembraneResiduals(outer_rest, yj[0], yj[1], yj[2], mu, lambda, 1.0, r)) return false;
  const MemOuter cost = Constant<MemOuter>(0.5) * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  return ExtractMixed<3>(cost, f, m);
}

// The hinge element's d1 (eta W_e) (12) and, if m != nullptr, its mixed Hessian (144).
SHELLSPACE_FLATTEN bool HingeElement(const HingeRest& rest, const std::array<const double*, 4>& y, double eta,
                                     double* f, double* m) {
  if (m == nullptr) {  // the deformed hinge in double (it does not vary)
    HingeInner r;
    if (!HingeBendingResidual(rest.angle, rest.stiffness, y[0], y[1], y[2], y[3], eta, &r)) return false;
    const HingeInner cost = Constant<HingeInner>(0.5) * (r * r);
    return ExpandGradient<4>(cost.v, f);
  }
  HingeOuter yj[4][3], r;
  SeedDeformedOuter<HingeOuter, 4>(y, yj);
  if (!HingeBendingResidual(HingeOuter(rest.angle), HingeOuter(rest.stiffness), yj[0], yj[1], yj[2], yj[3], eta, &r))
    return false;
  const HingeOuter cost = Constant<HingeOuter>(0.5) * (r * r);
  return ExtractMixed<4>(cost, f, m);
}

// The gradient of W[x, y] with respect to the deformed vertices y of one element (for
// the constant term d2 W[s_{k-1}, s_k]): rest data of x in double, y seeded as Jets.
SHELLSPACE_FLATTEN bool TriangleDeformedGradient(const std::array<const double*, 3>& x,
                                                 const std::array<const double*, 3>& y, double mu, double lambda,
                                                 double* f) {
  const MembraneRest<double> rest = ComputeMembraneRest(x[0], x[1], x[2]);
  MemInner yj[3][3], r[4];
  SeedVariables<MemInner, 3>(y, yj);
  if (!MembraneResiduals(rest, yj[0], yj[1], yj[2], mu, lambda, 1.0, r)) return false;
  const MemInner cost = Constant<MemInner>(0.5) * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  return ExpandGradient<3>(cost.v, f);
}

SHELLSPACE_FLATTEN bool HingeDeformedGradient(const std::array<const double*, 4>& x,
                                              const std::array<const double*, 4>& y, double eta, double* f) {
  HingeInner yj[4][3], r;
  SeedVariables<HingeInner, 4>(y, yj);
  if (!HingeBendingResidual(DihedralAngle(x[0], x[1], x[2], x[3]), HingeStiffness(x[0], x[1], x[2], x[3]), yj[0], yj[1],
                            yj[2], yj[3], eta, &r))
    return false;
  const HingeInner cost = Constant<HingeInner>(0.5) * (r * r);
  return ExpandGradient<4>(cost.v, f);
}

// M at s_{k+1} = s_k for one element: -J^T J, J the Jacobian of the element's
// residuals (MembraneResiduals, HingeBendingResidual) with respect to the deformed
// vertices at the rest state y = x. There every residual vanishes, so J^T J is the
// element's Hessian of W[x, .] at x exactly (the metric, docs/energies.md),
// and d1 d2 W = -d2 d2 W on the diagonal: first-order Jets give M there.
SHELLSPACE_FLATTEN bool TriangleMetric(const std::array<const double*, 3>& x, double mu, double lambda, double* m) {
  const MembraneRest<double> rest = ComputeMembraneRest(x[0], x[1], x[2]);
  MemInner yj[3][3], r[4];
  SeedVariables<MemInner, 3>(x, yj);
  if (!MembraneResiduals(rest, yj[0], yj[1], yj[2], mu, lambda, 1.0, r)) return false;
  return NegativeGaussNewton<3>(r, 4, m);
}

SHELLSPACE_FLATTEN bool HingeMetric(const std::array<const double*, 4>& x, double eta, double* m) {
  HingeInner yj[4][3], r;
  SeedVariables<HingeInner, 4>(x, yj);
  if (!HingeBendingResidual(DihedralAngle(x[0], x[1], x[2], x[3]), HingeStiffness(x[0], x[1], x[2], x[3]), yj[0], yj[1],
                            yj[2], yj[3], eta, &r))
    return false;
  return NegativeGaussNewton<4>(&r, 1, m);
}

}  // namespace internal
}  // namespace shellspace
