// Tests of the hand-derived reference energy (shellspace/reference.h): closed-form
// values, the identities the derivation rests on, derivatives against central finite
// differences, symmetry, invariances, the metric's kernel (paper, Theorem 2), angle
// wrapping, input checks, and the selections on the ~7k-vertex face meshes.
//
// Finite differences: central, step h = 1e-6 times the length scale (coordinates and
// edges are O(1) here). Truncation error is O(h^2) ~ 1e-12 and round-off
// ~ eps |E| / h ~ 1e-10 relative, so a normwise relative error bound of 1e-6 leaves a
// wide margin while any wrong term (errors O(1) relative) fails it.
#include "shellspace/reference.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "shellspace/mesh_io.h"
#include "test_util.h"

namespace shellspace {
namespace {

using Eigen::Matrix2d;
using Eigen::Matrix3d;
using Eigen::MatrixXd;
using Eigen::Vector3d;
using Eigen::VectorXd;
using reference::Derivatives;
using reference::DihedralAngle;
using reference::ElasticEnergyDerivatives;
using reference::HingeBending;
using reference::HingeElement;
using reference::MembraneElement;
using reference::MembraneTriangle;
using reference::Selection;

constexpr double kPi = 3.14159265358979323846;
constexpr double kFdStep = 1e-6;
constexpr double kFdTolerance = 1e-6;

// ---------------------------------------------------------------------------------
// Meshes and topology.

// (n x n) grid of vertices (i, j, 0), two counter-clockwise triangles per cell.
TriangleMesh GridPlate(int n) {
  TriangleMesh mesh;
  mesh.vertices.resize(n * n, 3);
  for (int j = 0; j < n; ++j) {
    for (int i = 0; i < n; ++i) mesh.vertices.row(j * n + i) << i, j, 0.0;
  }
  mesh.faces.resize(2 * (n - 1) * (n - 1), 3);
  int f = 0;
  for (int j = 0; j + 1 < n; ++j) {
    for (int i = 0; i + 1 < n; ++i) {
      const int v00 = j * n + i, v10 = v00 + 1, v01 = v00 + n, v11 = v01 + 1;
      mesh.faces.row(f++) << v00, v10, v11;
      mesh.faces.row(f++) << v00, v11, v01;
    }
  }
  return mesh;
}

// Flips faces of a closed surface star-shaped about the origin so normals point out.
void OrientOutward(TriangleMesh* mesh) {
  for (int f = 0; f < mesh->faces.rows(); ++f) {
    const Vector3d p0 = mesh->vertices.row(mesh->faces(f, 0)).transpose();
    const Vector3d p1 = mesh->vertices.row(mesh->faces(f, 1)).transpose();
    const Vector3d p2 = mesh->vertices.row(mesh->faces(f, 2)).transpose();
    if ((p1 - p0).cross(p2 - p0).dot(p0 + p1 + p2) < 0) std::swap(mesh->faces(f, 1), mesh->faces(f, 2));
  }
}

TriangleMesh Tetrahedron() {
  TriangleMesh mesh;
  mesh.vertices.resize(4, 3);
  mesh.vertices << 1, 1, 1, 1, -1, -1, -1, 1, -1, -1, -1, 1;
  mesh.faces.resize(4, 3);
  mesh.faces << 0, 1, 2, 0, 1, 3, 0, 2, 3, 1, 2, 3;
  OrientOutward(&mesh);
  return mesh;
}

// Unit icosahedron subdivided `levels` times (midpoints projected to the sphere).
TriangleMesh Icosphere(int levels) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Vector3d> v = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                             {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (Vector3d& p : v) p.normalize();
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<int, int>, int> midpoint;
    auto mid = [&](int a, int b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      const auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      v.push_back((v[a] + v[b]).normalized());
      return midpoint[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> refined;
    for (const auto& [a, b, c] : f) {
      const int ab = mid(a, b), bc = mid(b, c), ca = mid(c, a);
      refined.insert(refined.end(), {{a, ab, ca}, {b, bc, ab}, {c, ca, bc}, {ab, bc, ca}});
    }
    f = refined;
  }
  TriangleMesh mesh;
  mesh.vertices.resize(v.size(), 3);
  for (size_t i = 0; i < v.size(); ++i) mesh.vertices.row(i) = v[i].transpose();
  mesh.faces.resize(f.size(), 3);
  for (size_t i = 0; i < f.size(); ++i) mesh.faces.row(i) << f[i][0], f[i][1], f[i][2];
  OrientOutward(&mesh);
  return mesh;
}

// ---------------------------------------------------------------------------------
// Finite differences.

// Normwise relative error |fd - exact|_inf / |exact|_inf.
double RelativeError(const MatrixXd& fd, const MatrixXd& exact) {
  return (fd - exact).lpNorm<Eigen::Infinity>() / exact.lpNorm<Eigen::Infinity>();
}

// Central differences of a scalar (gradient) or of a vector function (Jacobian,
// column c = d f / d z_c).
VectorXd FdGradient(const std::function<double(const VectorXd&)>& f, const VectorXd& z, double h) {
  VectorXd g(z.size());
  for (Eigen::Index c = 0; c < z.size(); ++c) {
    VectorXd zp = z, zm = z;
    zp(c) += h;
    zm(c) -= h;
    g(c) = (f(zp) - f(zm)) / (2.0 * h);
  }
  return g;
}

MatrixXd FdJacobian(const std::function<VectorXd(const VectorXd&)>& f, const VectorXd& z, double h) {
  MatrixXd j;
  for (Eigen::Index c = 0; c < z.size(); ++c) {
    VectorXd zp = z, zm = z;
    zp(c) += h;
    zm(c) -= h;
    const VectorXd column = (f(zp) - f(zm)) / (2.0 * h);
    if (c == 0) j.resize(column.size(), z.size());
    j.col(c) = column;
  }
  return j;
}

// Errors of an element's gradient and its three Hessian blocks against finite
// differences; the element has n unknowns per shape (undeformed first).
struct ElementErrors {
  double gradient, hess_undeformed, hess_deformed, hess_mixed;
};

template <int kNumVertices, typename Evaluate>
ElementErrors CheckElement(const Evaluate& evaluate, const VectorXd& z) {
  constexpr int n = 3 * kNumVertices;
  auto unpack = [](const VectorXd& z, Vector3d* x, Vector3d* y) {
    for (int v = 0; v < kNumVertices; ++v) {
      x[v] = z.segment<3>(3 * v);
      y[v] = z.segment<3>(n + 3 * v);
    }
  };
  auto energy = [&](const VectorXd& w) {
    Vector3d x[kNumVertices], y[kNumVertices];
    unpack(w, x, y);
    return evaluate(x, y).energy;
  };
  auto gradient = [&](const VectorXd& w) {
    Vector3d x[kNumVertices], y[kNumVertices];
    unpack(w, x, y);
    return VectorXd(evaluate(x, y).gradient);
  };
  Vector3d x[kNumVertices], y[kNumVertices];
  unpack(z, x, y);
  const auto element = evaluate(x, y);
  const MatrixXd fd_hessian = FdJacobian(gradient, z, kFdStep);
  const MatrixXd& h = element.hessian;
  return {RelativeError(FdGradient(energy, z, kFdStep), element.gradient),
          RelativeError(fd_hessian.topLeftCorner(n, n), h.topLeftCorner(n, n)),
          RelativeError(fd_hessian.bottomRightCorner(n, n), h.bottomRightCorner(n, n)),
          std::max(RelativeError(fd_hessian.topRightCorner(n, n), h.topRightCorner(n, n)),
                   RelativeError(fd_hessian.bottomLeftCorner(n, n), h.bottomLeftCorner(n, n)))};
}

void ExpectWithinFdTolerance(const ElementErrors& e, const std::string& what) {
  EXPECT_LT(e.gradient, kFdTolerance) << what;
  EXPECT_LT(e.hess_undeformed, kFdTolerance) << what;
  EXPECT_LT(e.hess_deformed, kFdTolerance) << what;
  EXPECT_LT(e.hess_mixed, kFdTolerance) << what;
  std::printf("  %-34s FD rel. errors: grad %.1e  H_uu %.1e  H_dd %.1e  H_ud %.1e\n", what.c_str(), e.gradient,
              e.hess_undeformed, e.hess_deformed, e.hess_mixed);
}

auto EvaluateMembrane(double mu, double lambda) {
  return [mu, lambda](const Vector3d* x, const Vector3d* y) { return MembraneTriangle(x, y, mu, lambda); };
}

auto EvaluateHinge() {
  return [](const Vector3d* x, const Vector3d* y) { return HingeBending(x, y); };
}

// ---------------------------------------------------------------------------------
// Elements and closed forms.

// Wd(G) of an explicit 2x2 G, straight from the formula in energies.md.
double Density(const Matrix2d& G, double mu, double lambda) {
  return mu / 2 * G.trace() + lambda / 4 * G.determinant() - (mu / 2 + lambda / 4) * std::log(G.determinant()) -
         mu - lambda / 4;
}

// First fundamental form [e1 e2]^T [e1 e2] of a triangle, e1 = p1 - p0, e2 = p2 - p0.
Matrix2d FirstFundamentalForm(const Vector3d p[3]) {
  const Vector3d e1 = p[1] - p[0], e2 = p[2] - p[0];
  Matrix2d g;
  g << e1.dot(e1), e1.dot(e2), e1.dot(e2), e2.dot(e2);
  return g;
}

double Area(const Vector3d p[3]) { return 0.5 * (p[1] - p[0]).cross(p[2] - p[0]).norm(); }

Vector3d RandomPoint(std::mt19937* rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  return Vector3d(u(*rng), u(*rng), u(*rng));
}

Matrix3d RandomRotation(std::mt19937* rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Eigen::Quaterniond(n(*rng), n(*rng), n(*rng), n(*rng)).normalized().toRotationMatrix();
}

// A random triangle with area > 0.2 (well away from degenerate).
void RandomTriangle(std::mt19937* rng, Vector3d p[3]) {
  do {
    for (int i = 0; i < 3; ++i) p[i] = RandomPoint(rng);
  } while (Area(p) < 0.2);
}

// A deformed copy: rotated, translated and perturbed by up to `amplitude` per
// coordinate, with area > 0.05 (inside the barrier).
void RandomDeformation(const Vector3d x[], int n, double amplitude, std::mt19937* rng, Vector3d y[]) {
  const Matrix3d r = RandomRotation(rng);
  const Vector3d t = RandomPoint(rng);
  for (int i = 0; i < n; ++i) y[i] = r * x[i] + t + amplitude * RandomPoint(rng);
}

// The flat unit hinge with x_l rotated about the edge so that theta = phi:
// e = (1, 0, 0), x_k = (0.5, 1, 0) (face0 normal +z), x_l = (0.5, -cos phi, -sin phi),
// so n0 = (0, 0, 1), n1 = (0, -sin phi, cos phi), n0.n1 = cos phi, (n0 x n1).e = sin phi.
// Both triangles have area 1/2, so w = 3 |e|^2 / (A0 + A1) = 3.
void FoldedHinge(double phi, Vector3d p[4]) {
  p[0] = Vector3d(0, 0, 0);
  p[1] = Vector3d(1, 0, 0);
  p[2] = Vector3d(0.5, 1, 0);
  p[3] = Vector3d(0.5, -std::cos(phi), -std::sin(phi));
}

VectorXd Pack(const Vector3d* x, const Vector3d* y, int n) {
  VectorXd z(6 * n);
  for (int i = 0; i < n; ++i) {
    z.segment<3>(3 * i) = x[i];
    z.segment<3>(3 * n + 3 * i) = y[i];
  }
  return z;
}

TEST(MembraneTriangle, InPlaneStretchMatchesClosedForm) {
  // Right isosceles triangle (0,0,0), (1,0,0), (0,1,0): A = 1/2, g = I. Deformed by
  // diag(s1, s2) in the plane: g~ = G = diag(s1^2, s2^2), so
  //   W = 1/2 [mu/2 (s1^2 + s2^2) + lambda/4 s1^2 s2^2
  //            - (mu/2 + lambda/4) log(s1^2 s2^2) - mu - lambda/4].
  const double mu = 1.3, lambda = 0.7, s1 = 1.5, s2 = 0.8;
  const Vector3d x[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const Vector3d y[3] = {{0, 0, 0}, {s1, 0, 0}, {0, s2, 0}};
  const double t = s1 * s1 + s2 * s2, d = s1 * s1 * s2 * s2;
  const double expected =
      0.5 * (mu / 2 * t + lambda / 4 * d - (mu / 2 + lambda / 4) * std::log(d) - mu - lambda / 4);
  EXPECT_NEAR(MembraneTriangle(x, y, mu, lambda).energy, expected, 1e-15 * expected);
  // A rigid motion of the deformed triangle changes nothing.
  std::mt19937 rng(1);
  const Matrix3d r = RandomRotation(&rng);
  Vector3d moved[3];
  for (int i = 0; i < 3; ++i) moved[i] = r * y[i] + Vector3d(3, -2, 1);
  EXPECT_NEAR(MembraneTriangle(x, moved, mu, lambda).energy, expected, 1e-14 * expected);
}

TEST(MembraneTriangle, SimpleShearMatchesClosedForm) {
  // Shear F = [[1, gamma], [0, 1]]: g~ = F^T F, tr G = 2 + gamma^2, det G = 1, so
  // Wd = mu/2 gamma^2 and W = A mu gamma^2 / 2 = mu gamma^2 / 4.
  const double mu = 1.3, lambda = 0.7, gamma = 0.4;
  const Vector3d x[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const Vector3d y[3] = {{0, 0, 0}, {1, 0, 0}, {gamma, 1, 0}};
  const double expected = mu * gamma * gamma / 4;
  EXPECT_NEAR(MembraneTriangle(x, y, mu, lambda).energy, expected, 1e-15);
}

TEST(MembraneTriangle, EdgeLengthIdentitiesMatchExplicitMatrices) {
  // With a_i, b_i the squared lengths of the edges opposite vertex i and
  // 16 H(a) = 2 (a0 a1 + a1 a2 + a2 a0) - (a0^2 + a1^2 + a2^2):
  //   tr(g^{-1} g~) = 1 / (8 A^2) sum_i (b_j + b_k - b_i) a_i,  det(g^{-1} g~) = H(b) / H(a),
  // and the element energy is A Wd(g^{-1} g~).
  std::mt19937 rng(2);
  const double mu = 1.3, lambda = 0.7;
  auto heron = [](const Vector3d& a) {
    return (2 * (a(0) * a(1) + a(1) * a(2) + a(2) * a(0)) - a.squaredNorm()) / 16;
  };
  for (int trial = 0; trial < 100; ++trial) {
    Vector3d x[3], y[3];
    RandomTriangle(&rng, x);
    RandomDeformation(x, 3, 0.4, &rng, y);
    Vector3d a, b;
    for (int i = 0; i < 3; ++i) {
      a(i) = (x[(i + 2) % 3] - x[(i + 1) % 3]).squaredNorm();
      b(i) = (y[(i + 2) % 3] - y[(i + 1) % 3]).squaredNorm();
    }
    const Matrix2d G = FirstFundamentalForm(x).inverse() * FirstFundamentalForm(y);
    const double area = Area(x);
    double sum = 0;
    for (int i = 0; i < 3; ++i) sum += (b((i + 1) % 3) + b((i + 2) % 3) - b(i)) * a(i);
    EXPECT_NEAR(sum / (8 * area * area), G.trace(), 1e-12 * G.trace());
    EXPECT_NEAR(heron(a), area * area, 1e-12 * area * area);
    EXPECT_NEAR(heron(b) / heron(a), G.determinant(), 1e-11 * G.determinant());
    const double expected = area * Density(G, mu, lambda);
    EXPECT_NEAR(MembraneTriangle(x, y, mu, lambda).energy, expected, 1e-12 * std::max(1.0, expected));
  }
}

TEST(MembraneTriangle, DensityIsNonNegativeAndZeroAtIdentity) {
  std::mt19937 rng(3);
  const double mu = 1.3, lambda = 0.7;
  for (int trial = 0; trial < 1000; ++trial) {
    Vector3d x[3], y[3];
    RandomTriangle(&rng, x);
    RandomDeformation(x, 3, trial % 2 ? 1.0 : 0.05, &rng, y);
    // Wd = mu/2 (phi(s1) + phi(s2)) + lambda/4 phi(s1 s2) >= 0 with phi(s) = s - 1 - log s;
    // allow round-off of the O(1) terms that cancel.
    EXPECT_GE(MembraneTriangle(x, y, mu, lambda).energy, -1e-14);
    // Wd(I) = 0 and, W being minimal there in both arguments, both gradients vanish.
    // The direct form cancels O(A (mu + lambda)) = O(1) terms, so W(s, s) is 0 up to
    // a few ulps of 1 (either sign).
    for (int i = 0; i < 3; ++i) y[i] = x[i];
    const MembraneElement rest = MembraneTriangle(x, y, mu, lambda);
    EXPECT_NEAR(rest.energy, 0.0, 1e-14);
    EXPECT_LT(rest.gradient.lpNorm<Eigen::Infinity>(), 1e-14);
  }
}

TEST(MembraneTriangle, DegenerateDeformedTriangleIsInfiniteNotError) {
  const Vector3d x[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const Vector3d y[3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  const double energy = MembraneTriangle(x, y, 1.0, 1.0).energy;
  EXPECT_TRUE(std::isinf(energy) && energy > 0) << energy;
}

TEST(MembraneTriangle, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(4);
  for (int trial = 0; trial < 20; ++trial) {
    Vector3d x[3], y[3];
    RandomTriangle(&rng, x);
    RandomDeformation(x, 3, 0.4, &rng, y);
    ExpectWithinFdTolerance(CheckElement<3>(EvaluateMembrane(1.3, 0.7), Pack(x, y, 3)),
                            "membrane, random #" + std::to_string(trial));
  }
}

// The element Hessians are symmetric up to round-off (the assembly mirrors only the
// upper triangle of the diagonal blocks, so the lower one is checked here).
template <typename Element>
void ExpectSymmetric(const Element& e) {
  EXPECT_LT((e.hessian - e.hessian.transpose()).template lpNorm<Eigen::Infinity>(),
            1e-13 * e.hessian.template lpNorm<Eigen::Infinity>());
}

TEST(MembraneTriangle, HessianIsSymmetric) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 10; ++trial) {
    Vector3d x[3], y[3];
    RandomTriangle(&rng, x);
    RandomDeformation(x, 3, 0.4, &rng, y);
    ExpectSymmetric(MembraneTriangle(x, y, 1.3, 0.7));
  }
}

TEST(HingeBending, HessianIsSymmetric) {
  std::mt19937 rng(17);
  for (int trial = 0; trial < 10; ++trial) {
    Vector3d x[4], y[4];
    for (int i = 0; i < 4; ++i) x[i] = RandomPoint(&rng);
    RandomDeformation(x, 4, 0.5, &rng, y);
    ExpectSymmetric(HingeBending(x, y));
  }
}

// One side only (a path's end segments): the energy, that side's gradient half and its
// Hessian block equal the full evaluation's.
template <int kHalf, typename Element>
void ExpectSideMatches(const Element& full, const Element& undeformed, const Element& deformed) {
  const double g = full.gradient.template lpNorm<Eigen::Infinity>();
  const double h = full.hessian.template lpNorm<Eigen::Infinity>();
  EXPECT_EQ(undeformed.energy, full.energy);
  EXPECT_EQ(deformed.energy, full.energy);
  EXPECT_LE((undeformed.gradient.template head<kHalf>() - full.gradient.template head<kHalf>())
                .template lpNorm<Eigen::Infinity>(),
            1e-14 * g);
  EXPECT_LE((deformed.gradient.template tail<kHalf>() - full.gradient.template tail<kHalf>())
                .template lpNorm<Eigen::Infinity>(),
            1e-14 * g);
  EXPECT_LE((undeformed.hessian.template topLeftCorner<kHalf, kHalf>() -
             full.hessian.template topLeftCorner<kHalf, kHalf>())
                .template lpNorm<Eigen::Infinity>(),
            1e-14 * h);
  EXPECT_LE((deformed.hessian.template bottomRightCorner<kHalf, kHalf>() -
             full.hessian.template bottomRightCorner<kHalf, kHalf>())
                .template lpNorm<Eigen::Infinity>(),
            1e-14 * h);
  // The other side's derivatives are zero.
  EXPECT_TRUE(undeformed.gradient.template tail<kHalf>().isZero(0.0));
  EXPECT_TRUE(deformed.gradient.template head<kHalf>().isZero(0.0));
  Element masked = undeformed;
  masked.hessian.template topLeftCorner<kHalf, kHalf>().setZero();
  EXPECT_TRUE(masked.hessian.isZero(0.0));
  masked = deformed;
  masked.hessian.template bottomRightCorner<kHalf, kHalf>().setZero();
  EXPECT_TRUE(masked.hessian.isZero(0.0));
}

TEST(MembraneTriangle, OneSideEqualsThatSideOfTheFullEvaluation) {
  using reference::ElementOrder;
  using reference::ElementVariables;
  std::mt19937 rng(23);
  for (int trial = 0; trial < 10; ++trial) {
    Vector3d x[3], y[3];
    RandomTriangle(&rng, x);
    RandomDeformation(x, 3, 0.4, &rng, y);
    ExpectSideMatches<9>(MembraneTriangle(x, y, 1.3, 0.7),
                         MembraneTriangle(x, y, 1.3, 0.7, ElementOrder::kHessian, ElementVariables::kUndeformed),
                         MembraneTriangle(x, y, 1.3, 0.7, ElementOrder::kHessian, ElementVariables::kDeformed));
  }
}

TEST(HingeBending, OneSideEqualsThatSideOfTheFullEvaluation) {
  using reference::ElementOrder;
  using reference::ElementVariables;
  std::mt19937 rng(29);
  for (int trial = 0; trial < 10; ++trial) {
    Vector3d x[4], y[4];
    for (int i = 0; i < 4; ++i) x[i] = RandomPoint(&rng);
    RandomDeformation(x, 4, 0.5, &rng, y);
    ExpectSideMatches<12>(HingeBending(x, y), HingeBending(x, y, ElementOrder::kHessian, ElementVariables::kUndeformed),
                          HingeBending(x, y, ElementOrder::kHessian, ElementVariables::kDeformed));
  }
}

TEST(HingeBending, FoldedUnitHingeMatchesClosedForm) {
  Vector3d flat[4], folded[4];
  FoldedHinge(0.0, flat);
  FoldedHinge(kPi / 3, folded);
  EXPECT_NEAR(DihedralAngle(flat[0], flat[1], flat[2], flat[3]), 0.0, 1e-15);
  EXPECT_NEAR(DihedralAngle(folded[0], folded[1], folded[2], folded[3]), kPi / 3, 1e-15);
  // x_l folded up instead of down: concave seen from the normal side, negative.
  Vector3d up[4];
  FoldedHinge(-kPi / 3, up);
  EXPECT_NEAR(DihedralAngle(up[0], up[1], up[2], up[3]), -kPi / 3, 1e-15);
  // w = 3 for both the flat and the folded hinge (the fold keeps areas), so
  // W = 3 (pi/3)^2 = pi^2 / 3 in either direction.
  EXPECT_NEAR(HingeBending(flat, folded).energy, kPi * kPi / 3, 1e-14);
  EXPECT_NEAR(HingeBending(folded, flat).energy, kPi * kPi / 3, 1e-14);
  EXPECT_NEAR(HingeBending(folded, up).energy, 3 * (2 * kPi / 3) * (2 * kPi / 3), 1e-14);
  EXPECT_EQ(HingeBending(folded, folded).energy, 0.0);
}

TEST(HingeBending, ConvexClosedSurfacesHavePositiveAngles) {
  // Regular tetrahedron: dihedral angle acos(1/3) between faces, so every hinge
  // bends by theta = pi - acos(1/3) (positive with outward normals).
  const TriangleMesh tet = Tetrahedron();
  const Topology t = Topology::FromFaces(tet.faces, 4);
  ASSERT_EQ(t.hinges.size(), 6u);
  for (const Hinge& h : t.hinges) {
    const auto p = [&](int v) { return Vector3d(tet.vertices.row(v).transpose()); };
    EXPECT_NEAR(DihedralAngle(p(h.i), p(h.j), p(h.k), p(h.l)), kPi - std::acos(1.0 / 3.0), 1e-14);
  }
  const TriangleMesh sphere = Icosphere(2);
  const Topology ts = Topology::FromFaces(sphere.faces, static_cast<int>(sphere.vertices.rows()));
  for (const Hinge& h : ts.hinges) {
    const auto p = [&](int v) { return Vector3d(sphere.vertices.row(v).transpose()); };
    const double theta = DihedralAngle(p(h.i), p(h.j), p(h.k), p(h.l));
    EXPECT_GT(theta, 0.1);
    EXPECT_LT(theta, 0.5);
  }
}

TEST(HingeBending, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(6);
  int checked = 0;
  while (checked < 20) {
    Vector3d x[4], y[4];
    for (int i = 0; i < 4; ++i) x[i] = RandomPoint(&rng);
    RandomDeformation(x, 4, 0.5, &rng, y);
    const Vector3d t0[3] = {x[0], x[1], x[2]}, t1[3] = {x[1], x[0], x[3]};
    const Vector3d s0[3] = {y[0], y[1], y[2]}, s1[3] = {y[1], y[0], y[3]};
    if (std::min({Area(t0), Area(t1), Area(s0), Area(s1)}) < 0.1) continue;
    const double d = DihedralAngle(x[0], x[1], x[2], x[3]) - DihedralAngle(y[0], y[1], y[2], y[3]);
    if (std::abs(std::abs(d) - kPi) < 1e-2) continue;  // keep the FD stencil off the wrap
    ExpectWithinFdTolerance(CheckElement<4>(EvaluateHinge(), Pack(x, y, 4)),
                            "hinge, random #" + std::to_string(checked++));
  }
}

TEST(HingeBending, NearlyFlatFoldedOntoItselfIsFiniteAndSmooth) {
  // theta near +pi (x_l folded down almost onto x_k's side) for the undeformed hinge
  // and near -pi for the deformed one: d wraps to a small value.
  std::mt19937 rng(7);
  for (const double eps : {1e-2, 1e-3}) {
    Vector3d x[4], y[4];
    FoldedHinge(kPi - eps, x);
    FoldedHinge(-kPi + 2 * eps, y);
    x[2] += 0.1 * RandomPoint(&rng).cwiseProduct(Vector3d(1, 1, 0));  // generic in-plane shape
    const HingeElement e = HingeBending(x, y);
    ASSERT_TRUE(std::isfinite(e.energy));
    ASSERT_TRUE(e.gradient.allFinite());
    ASSERT_TRUE(e.hessian.allFinite());
    EXPECT_NEAR(DihedralAngle(x[0], x[1], x[2], x[3]), kPi - eps, 1e-12);
    ExpectWithinFdTolerance(CheckElement<4>(EvaluateHinge(), Pack(x, y, 4)),
                            "hinge near pi, eps " + std::to_string(eps));
  }
  // Exactly folded flat onto itself (theta = pi): still finite.
  Vector3d x[4], y[4];
  FoldedHinge(kPi, x);
  FoldedHinge(0.5, y);
  const HingeElement e = HingeBending(x, y);
  EXPECT_TRUE(std::isfinite(e.energy) && e.gradient.allFinite() && e.hessian.allFinite());
  EXPECT_NEAR(std::abs(DihedralAngle(x[0], x[1], x[2], x[3])), kPi, 1e-15);
}

TEST(HingeBending, DifferenceWrapsAndEnergyIsContinuousThroughPi) {
  // Undeformed theta = pi - 0.1; deformed phi runs through pi, where atan2 jumps to
  // phi - 2 pi. The wrapped difference is pi - 0.1 - phi throughout, so
  // W = 3 (pi - 0.1 - phi)^2, continuous.
  Vector3d x[4];
  FoldedHinge(kPi - 0.1, x);
  for (double phi = kPi - 0.2; phi <= kPi + 0.2; phi += 0.01) {
    Vector3d y[4];
    FoldedHinge(phi, y);
    const double expected = 3 * (kPi - 0.1 - phi) * (kPi - 0.1 - phi);
    EXPECT_NEAR(HingeBending(x, y).energy, expected, 1e-13) << "phi - pi = " << phi - kPi;
  }
  Vector3d y[4];
  FoldedHinge(kPi + 0.05, y);
  EXPECT_NEAR(DihedralAngle(y[0], y[1], y[2], y[3]), -kPi + 0.05, 1e-14);
  EXPECT_NEAR(HingeBending(x, y).energy, 3 * 0.15 * 0.15, 1e-13);
}

// ---------------------------------------------------------------------------------
// Assembled energy.

VectorXd Flatten(const Positions& s) { return Eigen::Map<const VectorXd>(s.data(), s.size()); }

Positions Unflatten(const VectorXd& z) { return Eigen::Map<const Positions>(z.data(), z.size() / 3, 3); }

struct MeshPair {
  Topology topology;
  Positions undeformed, deformed;
};

// Perturbed n x n plate (non-flat) and a perturbed, rigidly moved copy.
MeshPair RandomPlatePair(int n, std::mt19937* rng) {
  const TriangleMesh plate = GridPlate(n);
  MeshPair pair;
  pair.topology = Topology::FromFaces(plate.faces, n * n);
  pair.undeformed = testing::Perturb(plate.vertices, 0.2, rng);
  pair.deformed = testing::RandomRigidMotion(testing::Perturb(pair.undeformed, 0.2, rng), rng);
  return pair;
}

const Material kMaterial{1.3, 0.7, 0.1};  // eta large enough that bending shows in every check

TEST(ElasticEnergyDerivatives, SumOfElements) {
  std::mt19937 rng(8);
  const MeshPair p = RandomPlatePair(4, &rng);
  double membrane = 0, bending = 0;
  for (int f = 0; f < p.topology.num_faces(); ++f) {
    Vector3d x[3], y[3];
    for (int c = 0; c < 3; ++c) {
      x[c] = p.undeformed.row(p.topology.faces(f, c)).transpose();
      y[c] = p.deformed.row(p.topology.faces(f, c)).transpose();
    }
    membrane += MembraneTriangle(x, y, kMaterial.mu, kMaterial.lambda).energy;
  }
  for (const Hinge& h : p.topology.hinges) {
    const int v[4] = {h.i, h.j, h.k, h.l};
    Vector3d x[4], y[4];
    for (int c = 0; c < 4; ++c) {
      x[c] = p.undeformed.row(v[c]).transpose();
      y[c] = p.deformed.row(v[c]).transpose();
    }
    bending += HingeBending(x, y).energy;
  }
  const Derivatives d = ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, kMaterial);
  EXPECT_NEAR(d.membrane, membrane, 1e-14 * membrane);
  EXPECT_NEAR(d.bending, kMaterial.bending_weight * bending, 1e-14 * d.bending);
  EXPECT_EQ(d.total, d.membrane + d.bending);
  EXPECT_GT(d.bending, 1e-3 * d.membrane);  // the bending term is not negligible here
}

TEST(ElasticEnergyDerivatives, DerivativesMatchFiniteDifferences) {
  std::mt19937 rng(9);
  const MeshPair p = RandomPlatePair(4, &rng);
  const Derivatives d = ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, kMaterial);
  const int n = 3 * p.topology.num_vertices;
  Selection energy_only;
  energy_only.gradients = energy_only.hessians = false;
  Selection gradients_only;
  gradients_only.hessians = false;
  // z = (s, s~), 6m unknowns.
  VectorXd z(2 * n);
  z << Flatten(p.undeformed), Flatten(p.deformed);
  auto energy = [&](const VectorXd& w) {
    return ElasticEnergyDerivatives(p.topology, Unflatten(w.head(n)), Unflatten(w.tail(n)), kMaterial, energy_only)
        .total;
  };
  auto gradient = [&](const VectorXd& w) {
    const Derivatives e = ElasticEnergyDerivatives(p.topology, Unflatten(w.head(n)), Unflatten(w.tail(n)),
                                                   kMaterial, gradients_only);
    VectorXd g(2 * n);
    g << e.grad_undeformed, e.grad_deformed;
    return g;
  };
  VectorXd exact_gradient(2 * n);
  exact_gradient << d.grad_undeformed, d.grad_deformed;
  const VectorXd fd_gradient = FdGradient(energy, z, kFdStep);
  const MatrixXd fd_hessian = FdJacobian(gradient, z, kFdStep);
  const MatrixXd hxx(d.hess_undeformed), hyy(d.hess_deformed), hxy(d.hess_mixed);
  const ElementErrors e = {RelativeError(fd_gradient, exact_gradient),
                           RelativeError(fd_hessian.topLeftCorner(n, n), hxx),
                           RelativeError(fd_hessian.bottomRightCorner(n, n), hyy),
                           std::max(RelativeError(fd_hessian.topRightCorner(n, n), hxy),
                                    RelativeError(fd_hessian.bottomLeftCorner(n, n), hxy.transpose()))};
  ExpectWithinFdTolerance(e, "assembled 4x4 plate");
  // Each block separately too (the joint norm could hide a small wrong block).
  EXPECT_LT(RelativeError(fd_gradient.head(n), d.grad_undeformed), kFdTolerance);
  EXPECT_LT(RelativeError(fd_gradient.tail(n), d.grad_deformed), kFdTolerance);
}

TEST(ElasticEnergyDerivatives, DiagonalBlocksAreExactlySymmetric) {
  std::mt19937 rng(10);
  const MeshPair p = RandomPlatePair(5, &rng);
  const Derivatives d = ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, kMaterial);
  // Each element entry (p, q), p <= q, is emitted to both (p, q) and (q, p), so the
  // assembled matrices are symmetric bit for bit.
  const Eigen::SparseMatrix<double> tu = d.hess_undeformed.transpose(), td = d.hess_deformed.transpose();
  EXPECT_EQ((d.hess_undeformed - tu).norm(), 0.0);
  EXPECT_EQ((d.hess_deformed - td).norm(), 0.0);
  EXPECT_GT(d.hess_mixed.norm(), 0.0);
}

TEST(ElasticEnergyDerivatives, InvariantUnderRigidMotionsOfEitherArgument) {
  std::mt19937 rng(11);
  const MeshPair p = RandomPlatePair(5, &rng);
  const double w = ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, kMaterial).total;
  for (int trial = 0; trial < 5; ++trial) {
    const Positions moved_u = testing::RandomRigidMotion(p.undeformed, &rng);
    const Positions moved_d = testing::RandomRigidMotion(p.deformed, &rng);
    EXPECT_NEAR(ElasticEnergyDerivatives(p.topology, moved_u, p.deformed, kMaterial).total, w, 1e-12 * w);
    EXPECT_NEAR(ElasticEnergyDerivatives(p.topology, p.undeformed, moved_d, kMaterial).total, w, 1e-12 * w);
  }
}

TEST(ElasticEnergyDerivatives, RestStateIsACriticalPointWithMatchingBlocks) {
  // W[s, s] = 0 for every s and W >= 0, so at s~ = s: W = 0, both gradients vanish,
  // and differentiating grad_1 W[s, s] = grad_2 W[s, s] = 0 along s gives
  // H_uu + H_ud = 0 and H_ud^T + H_dd = 0, i.e. H_uu = H_dd = -H_ud.
  std::mt19937 rng(12);
  const MeshPair p = RandomPlatePair(5, &rng);
  const Derivatives d = ElasticEnergyDerivatives(p.topology, p.undeformed, p.undeformed, kMaterial);
  EXPECT_NEAR(d.total, 0.0, 1e-14);
  EXPECT_LT(d.grad_undeformed.lpNorm<Eigen::Infinity>(), 1e-13);
  EXPECT_LT(d.grad_deformed.lpNorm<Eigen::Infinity>(), 1e-13);
  const MatrixXd hxx(d.hess_undeformed), hyy(d.hess_deformed), hxy(d.hess_mixed);
  const double scale = hyy.lpNorm<Eigen::Infinity>();
  EXPECT_LT((hxx - hyy).lpNorm<Eigen::Infinity>(), 1e-13 * scale);
  EXPECT_LT((hxy + hyy).lpNorm<Eigen::Infinity>(), 1e-13 * scale);
}

// Eigenvalues of hess_deformed at s~ = s (the metric, up to a factor 2): PSD with
// exactly 6 near-zero eigenvalues (rigid motions, paper Theorem 2).
void ExpectSixDimensionalKernel(const Topology& topology, const Positions& shape, const std::string& what) {
  const Material material;  // defaults, eta = 1e-3
  const Derivatives d = ElasticEnergyDerivatives(topology, shape, shape, material);
  const MatrixXd h(d.hess_deformed);
  const VectorXd eig = Eigen::SelfAdjointEigenSolver<MatrixXd>(h, Eigen::EigenvaluesOnly).eigenvalues();
  const double max = eig(eig.size() - 1);
  EXPECT_GT(eig(0), -1e-10 * max) << what;
  for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(eig(i)), 1e-10 * max) << what << " eigenvalue " << i;
  EXPECT_GT(eig(6), 1e-7 * max) << what;
  std::printf("  %-28s |lambda_0..5| <= %.1e, lambda_6 = %.2e, lambda_max = %.2e\n", what.c_str(),
              eig.head(6).cwiseAbs().maxCoeff(), eig(6), max);
  // The kernel is the rigid motions: translations and infinitesimal rotations w x p.
  for (int axis = 0; axis < 3; ++axis) {
    VectorXd translation = VectorXd::Zero(h.rows()), rotation(h.rows());
    for (int v = 0; v < topology.num_vertices; ++v) {
      translation(3 * v + axis) = 1.0;
      rotation.segment<3>(3 * v) = Vector3d::Unit(axis).cross(Vector3d(shape.row(v).transpose()));
    }
    EXPECT_LT((h * translation).norm(), 1e-12 * max * translation.norm()) << what;
    EXPECT_LT((h * rotation).norm(), 1e-12 * max * rotation.norm()) << what;
  }
}

TEST(ElasticEnergyDerivatives, MetricKernelIsRigidMotionsOnClosedMesh) {
  std::mt19937 rng(13);
  const TriangleMesh sphere = Icosphere(1);
  const Topology t = Topology::FromFaces(sphere.faces, static_cast<int>(sphere.vertices.rows()));
  ExpectSixDimensionalKernel(t, sphere.vertices, "icosphere (42 vertices)");
  ExpectSixDimensionalKernel(t, testing::Perturb(sphere.vertices, 0.03, &rng), "perturbed icosphere");
}

TEST(ElasticEnergyDerivatives, MetricKernelIsRigidMotionsOnOpenPlate) {
  std::mt19937 rng(14);
  const TriangleMesh plate = GridPlate(5);
  const Topology t = Topology::FromFaces(plate.faces, 25);
  ExpectSixDimensionalKernel(t, testing::Perturb(plate.vertices, 0.2, &rng), "perturbed 5x5 plate");
}

TEST(ElasticEnergyDerivatives, SelectionSkipsAndSplitsConsistently) {
  std::mt19937 rng(15);
  const MeshPair p = RandomPlatePair(4, &rng);
  const Derivatives all = ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, kMaterial);
  Selection s;
  s.gradients = s.hessians = false;
  const Derivatives energy = ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, kMaterial, s);
  EXPECT_EQ(energy.total, all.total);
  EXPECT_EQ(energy.grad_undeformed.size(), 0);
  EXPECT_EQ(energy.hess_deformed.rows(), 0);
  s.gradients = true;
  const Derivatives gradient = ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, kMaterial, s);
  EXPECT_EQ(gradient.grad_deformed, all.grad_deformed);
  EXPECT_EQ(gradient.hess_mixed.rows(), 0);
  Selection membrane, bending;
  membrane.bending = false;
  bending.membrane = false;
  const Derivatives m = ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, kMaterial, membrane);
  const Derivatives b = ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, kMaterial, bending);
  EXPECT_EQ(m.bending, 0.0);
  EXPECT_EQ(b.membrane, 0.0);
  EXPECT_EQ(m.membrane, all.membrane);
  EXPECT_EQ(b.bending, all.bending);
  const double tol = 1e-14 * all.grad_undeformed.lpNorm<Eigen::Infinity>();
  EXPECT_LT((m.grad_undeformed + b.grad_undeformed - all.grad_undeformed).lpNorm<Eigen::Infinity>(), tol);
  const Eigen::SparseMatrix<double> sum = m.hess_mixed + b.hess_mixed;
  EXPECT_LT(MatrixXd(sum - all.hess_mixed).lpNorm<Eigen::Infinity>(),
            1e-14 * MatrixXd(all.hess_mixed).lpNorm<Eigen::Infinity>());
}

TEST(ElasticEnergyDerivatives, RejectsBadInput) {
  std::mt19937 rng(16);
  const MeshPair p = RandomPlatePair(3, &rng);
  const Positions short_shape = p.deformed.topRows(p.deformed.rows() - 1);
  EXPECT_THROW(ElasticEnergyDerivatives(p.topology, p.undeformed, short_shape, kMaterial), Error);
  EXPECT_THROW(ElasticEnergyDerivatives(p.topology, short_shape, p.deformed, kMaterial), Error);
  Topology bad = p.topology;
  bad.hinges[0].l = 99;
  EXPECT_THROW(ElasticEnergyDerivatives(bad, p.undeformed, p.deformed, kMaterial), Error);
  const Material negative{-1.0, 1.0, 1e-3};
  EXPECT_THROW(ElasticEnergyDerivatives(p.topology, p.undeformed, p.deformed, negative), Error);
}

TEST(ElasticEnergyDerivatives, SelectionsAgreeOnFaceMeshes) {
  // The energy-only, gradient and full evaluations of the ~7k-vertex faces agree and are
  // finite (their timings are bench/bench_energy's BM_Reference*).
  const std::string neutral_path = testing::SharedDataPath("faces/neutral.ply");
  const std::string smile_path = testing::SharedDataPath("faces/smile.ply");
  if (neutral_path.empty() || smile_path.empty()) GTEST_SKIP() << "../shared/data/faces/ is absent";
  const MeshData neutral = ReadMesh(neutral_path), smile = ReadMesh(smile_path);
  ASSERT_EQ(neutral.faces, smile.faces);
  const Topology t = Topology::FromFaces(neutral.faces, static_cast<int>(neutral.vertices.rows()));
  const Material material;
  Selection energy, gradient, hessian;
  energy.gradients = energy.hessians = false;
  gradient.hessians = false;
  const Derivatives e = ElasticEnergyDerivatives(t, neutral.vertices, smile.vertices, material, energy);
  const Derivatives g = ElasticEnergyDerivatives(t, neutral.vertices, smile.vertices, material, gradient);
  const Derivatives h = ElasticEnergyDerivatives(t, neutral.vertices, smile.vertices, material, hessian);
  EXPECT_TRUE(std::isfinite(h.total) && h.total > 0);
  EXPECT_EQ(e.total, h.total);
  EXPECT_TRUE(g.grad_undeformed.allFinite() && g.grad_deformed.allFinite());
}

}  // namespace
}  // namespace shellspace
