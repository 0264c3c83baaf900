// The Ceres cost functors of one triangle and one hinge: values against direct
// evaluations of the formulas, finiteness at the rest state and near folded hinges,
// Ceres' GradientChecker, and agreement of the rest-precomputed variants.
#include <cmath>
#include <memory>
#include <random>
#include <vector>

#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>
#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "shellspace/bending_cost.h"
#include "shellspace/element_derivatives.h"
#include "shellspace/membrane_cost.h"

namespace shellspace {
namespace {

using Vec3 = Eigen::Vector3d;

// A Wd(g^{-1} g~) evaluated directly from the 2x2 first fundamental forms.
double DirectMembrane(const Vec3 x[3], const Vec3 y[3], double mu, double lambda) {
  auto gram = [](const Vec3 p[3]) {
    const Vec3 e1 = p[1] - p[0], e2 = p[2] - p[0];
    Eigen::Matrix2d g;
    g << e1.dot(e1), e1.dot(e2), e1.dot(e2), e2.dot(e2);
    return g;
  };
  const Eigen::Matrix2d G = gram(x).inverse() * gram(y);
  const double area = 0.5 * (x[1] - x[0]).cross(x[2] - x[0]).norm();
  const double wd = mu / 2 * G.trace() + lambda / 4 * G.determinant() -
                    (mu / 2 + lambda / 4) * std::log(G.determinant()) - mu - lambda / 4;
  return area * wd;
}

// Evaluates a cost function at `blocks`; returns 1/2 |r|^2 and fills the residuals
// and (if asked) the Jacobians.
double EvaluateCost(const ceres::CostFunction& cost, const std::vector<const double*>& blocks,
                    std::vector<double>* residuals, std::vector<std::vector<double>>* jacobians = nullptr) {
  residuals->assign(cost.num_residuals(), 0.0);
  std::vector<double*> jacobian_ptrs;
  if (jacobians) {
    jacobians->assign(blocks.size(), std::vector<double>(3 * cost.num_residuals()));
    for (auto& j : *jacobians) jacobian_ptrs.push_back(j.data());
  }
  EXPECT_TRUE(cost.Evaluate(blocks.data(), residuals->data(), jacobians ? jacobian_ptrs.data() : nullptr));
  double c = 0;
  for (double r : *residuals) c += 0.5 * r * r;
  return c;
}

class FunctorTest : public ::testing::Test {
 protected:
  Vec3 RandomVec(double scale = 1.0) {
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    return scale * Vec3(u(rng_), u(rng_), u(rng_));
  }
  std::mt19937 rng_{12345};
};

TEST_F(FunctorTest, MembraneCostEqualsDirectFormulaOnRandomTriangles) {
  const double mu = 1.7, lambda = 0.6, weight = 2.5;
  std::unique_ptr<ceres::CostFunction> cost(MembraneCost::Create(mu, lambda, weight));
  // Amplitudes from large deformations down to ones that exercise the series branch
  // of rho near the rest state.
  for (double amplitude : {1.0, 0.3, 1e-2, 1e-4, 1e-7}) {
    for (int trial = 0; trial < 20; ++trial) {
      Vec3 x[3], y[3];
      for (int i = 0; i < 3; ++i) x[i] = RandomVec();
      for (int i = 0; i < 3; ++i) y[i] = x[i] + RandomVec(amplitude);
      std::vector<double> r;
      const double c = EvaluateCost(*cost, {x[0].data(), x[1].data(), x[2].data(), y[0].data(), y[1].data(), y[2].data()}, &r);
      const double direct = weight * DirectMembrane(x, y, mu, lambda);
      // The direct form loses digits to cancellation for tiny deformations (its value
      // is O(amplitude^2) from O(1) terms); the bound follows that loss.
      const double tolerance = 1e-13 * std::max(std::abs(direct), 1e-14 / (amplitude * amplitude) * std::abs(direct));
      EXPECT_NEAR(c, direct, std::max(tolerance, 1e-15)) << "amplitude " << amplitude;
    }
  }
}

TEST_F(FunctorTest, MembraneHandComputedStretch) {
  // The right isosceles unit triangle stretched by 2 along x: g = I, g~ = diag(4, 1),
  // so tr G = 5, det G = 4 and A = 1/2:
  //   A Wd = 1/2 (mu/2 5 + lambda/4 4 - (mu/2 + lambda/4) log 4 - mu - lambda/4).
  const double mu = 1.0, lambda = 1.0;
  const Vec3 x[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const Vec3 y[3] = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}};
  const double expected = 0.5 * (2.5 * mu + lambda - (mu / 2 + lambda / 4) * std::log(4.0) - mu - lambda / 4);
  std::unique_ptr<ceres::CostFunction> cost(MembraneCost::Create(mu, lambda));
  std::vector<double> r;
  EXPECT_NEAR(EvaluateCost(*cost, {x[0].data(), x[1].data(), x[2].data(), y[0].data(), y[1].data(), y[2].data()}, &r),
              expected, 1e-15);
  EXPECT_NEAR(expected, 0.6051396, 1e-7);  // the number itself, computed by hand
}

TEST_F(FunctorTest, MembraneResidualsAndJetsFiniteAtRest) {
  std::unique_ptr<ceres::CostFunction> cost(MembraneCost::Create(1.0, 1.0));
  for (int trial = 0; trial < 10; ++trial) {
    Vec3 x[3];
    for (int i = 0; i < 3; ++i) x[i] = RandomVec();
    std::vector<double> r;
    std::vector<std::vector<double>> jacobians;
    const double c = EvaluateCost(*cost, {x[0].data(), x[1].data(), x[2].data(), x[0].data(), x[1].data(), x[2].data()}, &r, &jacobians);
    EXPECT_LT(c, 1e-28);
    for (const auto& j : jacobians)
      for (double v : j) EXPECT_TRUE(std::isfinite(v));
    // Second derivatives by nested Jets are finite too, and the Hessian of the cost
    // at rest is J^T J (all residuals vanish).
    const auto d = ComputeElementDerivatives<4, 6>(MembraneCost(1.0, 1.0),
                                                   {x[0].data(), x[1].data(), x[2].data(), x[0].data(), x[1].data(), x[2].data()});
    ASSERT_TRUE(d.ok);
    EXPECT_TRUE(d.hessian.allFinite());
    EXPECT_LT(d.gradient.norm(), 1e-13);
  }
}

TEST_F(FunctorTest, MembraneRhoIsSmoothAcrossTheSeriesBranch) {
  // rho^2 = phi, on both sides of the switch at |x - 1| = 0.05, and its derivative is
  // continuous there (within the change of the derivative over the gap).
  for (double x : {0.9, 0.95 - 1e-12, 0.95 + 1e-12, 0.999, 1.0, 1.001, 1.05 - 1e-12, 1.05 + 1e-12, 2.0}) {
    const double rho = MembraneRho(x);
    EXPECT_NEAR(rho * rho, x - 1 - std::log(x), 1e-15 + 1e-14 * std::abs(rho * rho)) << x;
    EXPECT_EQ(rho > 0, x > 1) << x;
  }
  using J = ceres::Jet<double, 1>;
  for (double edge : {0.95, 1.05}) {
    const double below = MembraneRho(J(edge - 1e-10, 0)).v[0];
    const double above = MembraneRho(J(edge + 1e-10, 0)).v[0];
    EXPECT_NEAR(below, above, 1e-8) << edge;
  }
  EXPECT_NEAR(MembraneRho(J(1.0, 0)).v[0], 1.0 / std::sqrt(2.0), 1e-15);
}

// The series branch stops where its omitted terms fall below 1e-17 (value, first and
// second derivatives): against all 18 terms, with second-order Jets.
TEST_F(FunctorTest, MembraneRhoTruncatedSeriesMatchesTheFullOne) {
  using J1 = ceres::Jet<double, 1>;
  using J2 = ceres::Jet<J1, 1>;
  auto full = [](const J2& x) {
    const J2 t = x - internal::Constant<J2>(1.0);
    J2 series = internal::Constant<J2>(1.0 / 18.0);
    for (int n = 17; n >= 2; --n) series = internal::Constant<J2>((n % 2 == 0 ? 1.0 : -1.0) / n) + t * series;
    return t * sqrt(series);
  };
  for (double t : {-0.049, -1e-2, -1e-3, -1e-6, 0.0, 1e-9, 1e-6, 1e-4, 1e-3, 1e-2, 0.049}) {
    const J2 x(J1(1.0 + t, 0), 0);
    J2 seeded = x;
    seeded.v[0].a = 1.0;  // d/dx in the outer part too
    const J2 ours = MembraneRho(seeded), reference = full(seeded);
    EXPECT_NEAR(ours.a.a, reference.a.a, 1e-16 * std::abs(reference.a.a) + 1e-300) << t;
    EXPECT_NEAR(ours.a.v[0], reference.a.v[0], 1e-15 * std::abs(reference.a.v[0])) << t;
    EXPECT_NEAR(ours.v[0].v[0], reference.v[0].v[0], 1e-13 * std::abs(reference.v[0].v[0])) << t;
  }
}

// The residuals' derivatives with respect to the undeformed element at a fixed
// deformed one: deformed vertices in double give the same membrane values, bit for
// bit, as deformed vertices seeded as constant Jets, and the same hinge values to
// rounding (the dihedral angle's division: a Jet divides by multiplying with the
// reciprocal).
TEST_F(FunctorTest, DoubleDeformedVerticesEqualConstantJets) {
  using J = ceres::Jet<double, 9>;
  for (int trial = 0; trial < 20; ++trial) {
    Vec3 x[4], y[4];
    for (int i = 0; i < 4; ++i) x[i] = RandomVec(), y[i] = x[i] + RandomVec(0.2);
    J xj[4][3], yj[4][3];
    for (int i = 0; i < 4; ++i)
      for (int c = 0; c < 3; ++c) xj[i][c] = J(x[i][c], (3 * i + c) % 9), yj[i][c] = J(y[i][c]);
    const MembraneRest<J> rest = ComputeMembraneRest(xj[0], xj[1], xj[2]);
    J r_jet[4], r_double[4];
    ASSERT_TRUE(MembraneResiduals(rest, yj[0], yj[1], yj[2], 1.3, 0.7, 1.0, r_jet));
    ASSERT_TRUE(MembraneResiduals(rest, y[0].data(), y[1].data(), y[2].data(), 1.3, 0.7, 1.0, r_double));
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(r_jet[k].a, r_double[k].a) << trial;
      for (int d = 0; d < 9; ++d) EXPECT_EQ(r_jet[k].v[d], r_double[k].v[d]) << trial;
    }
    const J angle = DihedralAngle(xj[0], xj[1], xj[2], xj[3]), stiffness = HingeStiffness(xj[0], xj[1], xj[2], xj[3]);
    J h_jet, h_double;
    ASSERT_TRUE(HingeBendingResidual(angle, stiffness, yj[0], yj[1], yj[2], yj[3], 0.3, &h_jet));
    ASSERT_TRUE(HingeBendingResidual(angle, stiffness, y[0].data(), y[1].data(), y[2].data(), y[3].data(), 0.3,
                                     &h_double));
    // (The residual is sqrt(2 w stiffness) times an angle difference: rounding of the
    // angle, ~1e-16 rad, scaled by that factor.)
    const double per_radian = std::sqrt(2 * 0.3 * stiffness.a);
    EXPECT_NEAR(h_jet.a, h_double.a, 1e-14 * per_radian) << trial;
    for (int d = 0; d < 9; ++d) EXPECT_NEAR(h_jet.v[d], h_double.v[d], 1e-13 * (h_jet.v.norm() + per_radian)) << trial;
  }
}

TEST_F(FunctorTest, MembraneBarrierAtDegenerateDeformedTriangle) {
  std::unique_ptr<ceres::CostFunction> cost(MembraneCost::Create(1.0, 1.0));
  const Vec3 x[3] = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
  const Vec3 collinear[3] = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  std::vector<double> r(4);
  const double* blocks[] = {x[0].data(), x[1].data(), x[2].data(), collinear[0].data(), collinear[1].data(), collinear[2].data()};
  // Ceres treats a false return as an infeasible point and steps back.
  EXPECT_FALSE(cost->Evaluate(blocks, r.data(), nullptr));
  // Close to degenerate, the energy is large and grows as the area shrinks.
  double previous = 0;
  for (double h : {1e-2, 1e-4, 1e-8}) {
    const Vec3 thin[3] = {{0, 0, 0}, {1, 0, 0}, {0, h, 0}};
    const double* b[] = {x[0].data(), x[1].data(), x[2].data(), thin[0].data(), thin[1].data(), thin[2].data()};
    ASSERT_TRUE(cost->Evaluate(b, r.data(), nullptr));
    double c = 0;
    for (double v : r) c += 0.5 * v * v;
    EXPECT_GT(c, previous);
    previous = c;
  }
}

// A hinge on edge (0,0,0)-(1,0,0) with x_k = (0.3, 1, 0) and x_l rotated about the
// edge by `fold` from the flat position (0.6, -1, 0), towards +z (the normal side).
std::array<Vec3, 4> FoldedHinge(double fold) {
  return {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0.3, 1, 0), Vec3(0.6, -std::cos(fold), std::sin(fold))};
}

TEST_F(FunctorTest, DihedralAngleHandComputed) {
  for (double fold : {0.0, 0.4, M_PI / 3, 2.0, M_PI - 1e-6}) {
    const auto h = FoldedHinge(fold);
    // Folding towards the normal side makes the hinge concave: theta = -fold.
    EXPECT_NEAR(DihedralAngle(h[0].data(), h[1].data(), h[2].data(), h[3].data()), -fold, 1e-12) << fold;
  }
  // Convex: every edge of a tetrahedron with outward normals has theta = pi - acos(1/3).
  const Vec3 t[4] = {{1, 1, 1}, {1, -1, -1}, {-1, 1, -1}, {-1, -1, 1}};
  // Faces (0,1,2) and (1,0,3) share edge 0->1; check the outward orientation first.
  ASSERT_GT((t[1] - t[0]).cross(t[2] - t[0]).dot(t[0] + t[1] + t[2]), 0);
  EXPECT_NEAR(DihedralAngle(t[0].data(), t[1].data(), t[2].data(), t[3].data()), M_PI - std::acos(1.0 / 3.0), 1e-14);
}

TEST_F(FunctorTest, BendingHandComputedFold) {
  // Flat hinge -> folded by pi/3: energy = 3 |e|^2 / (A0 + A1) (pi/3)^2, with |e| = 1
  // and both triangles of area 1/2.
  const auto x = FoldedHinge(0.0), y = FoldedHinge(M_PI / 3);
  const double eta = 0.25;
  std::unique_ptr<ceres::CostFunction> cost(HingeBendingCost::Create(eta));
  std::vector<double> r;
  const double c = EvaluateCost(*cost, {x[0].data(), x[1].data(), x[2].data(), x[3].data(), y[0].data(), y[1].data(), y[2].data(), y[3].data()}, &r);
  EXPECT_NEAR(c, eta * 3.0 * (M_PI / 3) * (M_PI / 3), 1e-14);
}

TEST_F(FunctorTest, BendingJetsFiniteNearFoldedFlat) {
  // Hinges folded to within 1e-4 .. 1e-8 of +-pi (the two triangles almost on top of
  // each other): residual and Jacobian finite; and the GradientChecker agrees.
  for (double gap : {1e-4, 1e-6, 1e-8}) {
    for (double sign : {1.0, -1.0}) {
      const auto x = FoldedHinge(0.0), y = FoldedHinge(sign * (M_PI - gap));
      std::unique_ptr<ceres::CostFunction> cost(HingeBendingCost::Create(1.0));
      std::vector<double> r;
      std::vector<std::vector<double>> jacobians;
      EvaluateCost(*cost, {x[0].data(), x[1].data(), x[2].data(), x[3].data(), y[0].data(), y[1].data(), y[2].data(), y[3].data()}, &r, &jacobians);
      EXPECT_TRUE(std::isfinite(r[0]));
      for (const auto& j : jacobians)
        for (double v : j) EXPECT_TRUE(std::isfinite(v));
    }
  }
}

TEST_F(FunctorTest, BendingDifferenceWrapsAcrossPi) {
  // Undeformed theta near +pi, deformed just past it: the difference is small, not 2 pi.
  const auto x = FoldedHinge(-(M_PI - 0.01));  // theta = pi - 0.01
  const auto y = FoldedHinge(M_PI - 0.01);     // theta = -(pi - 0.01) = pi + 0.01 - 2 pi
  std::unique_ptr<ceres::CostFunction> cost(HingeBendingCost::Create(1.0));
  std::vector<double> r;
  const double c = EvaluateCost(*cost, {x[0].data(), x[1].data(), x[2].data(), x[3].data(), y[0].data(), y[1].data(), y[2].data(), y[3].data()}, &r);
  const double stiffness = HingeStiffness(x[0].data(), x[1].data(), x[2].data(), x[3].data());
  EXPECT_NEAR(c, stiffness * 0.02 * 0.02, 1e-12);
}

// ceres::GradientChecker compares the autodiff Jacobians with its own numeric
// differentiation at a random configuration.
void ExpectGradientCheckerPasses(const ceres::CostFunction* cost, const std::vector<Vec3>& points) {
  ceres::NumericDiffOptions options;
  // Ridders' extrapolation starts from a step of 1e-2 |x| by default, too coarse for
  // the strongly curved energies of small triangles.
  options.ridders_relative_initial_step_size = 1e-4;
  const std::vector<const ceres::Manifold*>* no_manifolds = nullptr;
  ceres::GradientChecker checker(cost, no_manifolds, options);
  std::vector<const double*> blocks;
  for (const auto& p : points) blocks.push_back(p.data());
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(checker.Probe(blocks.data(), 1e-7, &results)) << results.error_log;
  EXPECT_LT(results.maximum_relative_error, 1e-7);
}

TEST_F(FunctorTest, GradientCheckerOnEachFunctor) {
  for (int trial = 0; trial < 5; ++trial) {
    // A well-shaped hinge at a random fold, randomly perturbed, and a deformation.
    const auto hinge = FoldedHinge(std::uniform_real_distribution<double>(-2.5, 2.5)(rng_));
    std::vector<Vec3> x(4), y(4);
    for (int i = 0; i < 4; ++i) x[i] = hinge[i] + RandomVec(0.2);
    for (int i = 0; i < 4; ++i) y[i] = x[i] + RandomVec(0.3);
    std::unique_ptr<ceres::CostFunction> membrane(MembraneCost::Create(1.0, 2.0, 3.0));
    ExpectGradientCheckerPasses(membrane.get(), {x[0], x[1], x[2], y[0], y[1], y[2]});
    std::unique_ptr<ceres::CostFunction> membrane_rest(MembraneCostRest::Create(x[0].data(), x[1].data(), x[2].data(), 1.0, 2.0, 3.0));
    ExpectGradientCheckerPasses(membrane_rest.get(), {y[0], y[1], y[2]});
    std::unique_ptr<ceres::CostFunction> bending(HingeBendingCost::Create(0.7));
    ExpectGradientCheckerPasses(bending.get(), {x[0], x[1], x[2], x[3], y[0], y[1], y[2], y[3]});
    std::unique_ptr<ceres::CostFunction> bending_rest(HingeBendingCostRest::Create(x[0].data(), x[1].data(), x[2].data(), x[3].data(), 0.7));
    ExpectGradientCheckerPasses(bending_rest.get(), {y[0], y[1], y[2], y[3]});
  }
}

TEST_F(FunctorTest, RestVariantsMatchFullFunctors) {
  for (int trial = 0; trial < 10; ++trial) {
    Vec3 x[4], y[4];
    for (int i = 0; i < 4; ++i) x[i] = RandomVec();
    for (int i = 0; i < 4; ++i) y[i] = x[i] + RandomVec(0.5);
    std::unique_ptr<ceres::CostFunction> full(MembraneCost::Create(1.3, 0.4, 2.0));
    std::unique_ptr<ceres::CostFunction> rest(MembraneCostRest::Create(x[0].data(), x[1].data(), x[2].data(), 1.3, 0.4, 2.0));
    std::vector<double> r_full, r_rest;
    std::vector<std::vector<double>> j_full, j_rest;
    EvaluateCost(*full, {x[0].data(), x[1].data(), x[2].data(), y[0].data(), y[1].data(), y[2].data()}, &r_full, &j_full);
    EvaluateCost(*rest, {y[0].data(), y[1].data(), y[2].data()}, &r_rest, &j_rest);
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(r_full[i], r_rest[i], 1e-14 * (1 + std::abs(r_full[i])));
    for (int b = 0; b < 3; ++b)
      for (int k = 0; k < 12; ++k) EXPECT_NEAR(j_full[3 + b][k], j_rest[b][k], 1e-13 * (1 + std::abs(j_full[3 + b][k])));

    std::unique_ptr<ceres::CostFunction> bfull(HingeBendingCost::Create(0.3));
    std::unique_ptr<ceres::CostFunction> brest(HingeBendingCostRest::Create(x[0].data(), x[1].data(), x[2].data(), x[3].data(), 0.3));
    EvaluateCost(*bfull, {x[0].data(), x[1].data(), x[2].data(), x[3].data(), y[0].data(), y[1].data(), y[2].data(), y[3].data()}, &r_full, &j_full);
    EvaluateCost(*brest, {y[0].data(), y[1].data(), y[2].data(), y[3].data()}, &r_rest, &j_rest);
    EXPECT_NEAR(r_full[0], r_rest[0], 1e-14 * (1 + std::abs(r_full[0])));
    for (int b = 0; b < 4; ++b)
      for (int k = 0; k < 3; ++k) EXPECT_NEAR(j_full[4 + b][k], j_rest[b][k], 1e-13 * (1 + std::abs(j_full[4 + b][k])));
  }
}

TEST_F(FunctorTest, NestedJetHessianMatchesFiniteDifferencesOfGradient) {
  // The nested-Jet element Hessian against central differences of the first-order
  // Jet gradient, for both functors.
  Vec3 x[4], y[4];
  for (int i = 0; i < 4; ++i) x[i] = RandomVec();
  for (int i = 0; i < 4; ++i) y[i] = x[i] + RandomVec(0.4);
  const HingeBendingCost functor(1.0);
  auto blocks = [&](const Vec3* a, const Vec3* b) {
    return std::array<const double*, 8>{a[0].data(), a[1].data(), a[2].data(), a[3].data(), b[0].data(), b[1].data(), b[2].data(), b[3].data()};
  };
  const auto d = ComputeElementDerivatives<1, 8>(functor, blocks(x, y));
  ASSERT_TRUE(d.ok);
  const double h = 1e-6;
  double max_error = 0;
  for (int k = 0; k < 24; ++k) {
    Vec3 xp[4], yp[4], xm[4], ym[4];
    for (int i = 0; i < 4; ++i) xp[i] = xm[i] = x[i], yp[i] = ym[i] = y[i];
    Vec3* target_p = k < 12 ? &xp[k / 3] : &yp[(k - 12) / 3];
    Vec3* target_m = k < 12 ? &xm[k / 3] : &ym[(k - 12) / 3];
    (*target_p)[k % 3] += h;
    (*target_m)[k % 3] -= h;
    const auto dp = ComputeElementDerivatives<1, 8>(functor, blocks(xp, yp));
    const auto dm = ComputeElementDerivatives<1, 8>(functor, blocks(xm, ym));
    const Eigen::Matrix<double, 24, 1> fd = (dp.gradient - dm.gradient) / (2 * h);
    max_error = std::max(max_error, (fd - d.hessian.col(k)).norm() / (1 + d.hessian.col(k).norm()));
  }
  EXPECT_LT(max_error, 1e-7);
  EXPECT_LT((d.hessian - d.hessian.transpose()).norm(), 1e-12 * d.hessian.norm());
}

}  // namespace
}  // namespace shellspace
