// The whole energy W[s, s~]: the Ceres problem's cost, the functors' evaluation and the
// hand-derived reference agree; autodiff gradients (Ceres Jacobians) and Hessians
// (nested Jets) match the hand-derived ones and central finite differences on random
// and on shipped meshes; invariances; the metric's kernel is the rigid motions.
#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <ceres/crs_matrix.h>
#include <ceres/problem.h>
#include <gtest/gtest.h>
#include <Eigen/Dense>

#include "shellspace/elastic_energy.h"
#include "shellspace/procedural.h"
#include "shellspace/reference.h"
#include "shellspace/shape.h"
#include "shellspace/topology.h"
#include "test_util.h"

namespace shellspace {
namespace {

using Eigen::MatrixXd;
using Eigen::VectorXd;

double MaxRelativeError(const MatrixXd& a, const MatrixXd& b) {
  return (a - b).cwiseAbs().maxCoeff() / std::max(b.cwiseAbs().maxCoeff(), 1e-300);
}

double MaxRelativeError(const Eigen::SparseMatrix<double>& a, const Eigen::SparseMatrix<double>& b) {
  const Eigen::SparseMatrix<double> d = a - b;
  return d.coeffs().cwiseAbs().maxCoeff() / std::max(b.coeffs().cwiseAbs().maxCoeff(), 1e-300);
}

struct Scene {
  std::string name;
  Topology topology;
  Positions undeformed, deformed;
};

// Small random and procedural scenes: every vertex perturbed, so that nothing is
// special (no flat hinge, no right angle).
std::vector<Scene> SmallScenes() {
  std::mt19937 rng(7);
  std::vector<Scene> scenes;
  const TriangleMesh plate = MakePlate(4, 3);
  const Positions plate_x = testing::Perturb(plate.vertices, 0.05, &rng);
  scenes.push_back({"plate", Topology::FromFaces(plate.faces, plate.vertices.rows()), plate_x,
                    testing::Perturb(BendPlate(plate_x, 1.0, 0.5), 0.05, &rng)});
  const TriangleMesh sphere = MakeSphere(1);
  const Positions sphere_x = testing::Perturb(sphere.vertices, 0.05, &rng);
  Positions squashed = sphere_x;
  squashed.col(2) *= 0.6;
  scenes.push_back({"sphere", Topology::FromFaces(sphere.faces, sphere.vertices.rows()), sphere_x,
                    testing::Perturb(squashed, 0.05, &rng)});
  const TriangleMesh cylinder = MakeCylinder(6, 3);
  const Positions cylinder_x = testing::Perturb(cylinder.vertices, 0.02, &rng);
  scenes.push_back({"cylinder", Topology::FromFaces(cylinder.faces, cylinder.vertices.rows()), cylinder_x,
                    testing::Perturb(TwistCylinder(cylinder_x, 1.0), 0.02, &rng)});
  return scenes;
}

Material TestMaterial() { return Material{1.3, 0.7, 0.05}; }

// Ceres' gradient of the problem built by AddElasticEnergy, both shapes variable:
// (grad undeformed, grad deformed) and the cost.
double CeresGradient(const Scene& s, const Material& material, VectorXd* g_undeformed, VectorXd* g_deformed) {
  Positions x = s.undeformed, y = s.deformed;
  ceres::Problem problem;
  AddElasticEnergy(&problem, s.topology, x.data(), y.data(), material);
  ceres::Problem::EvaluateOptions options;
  for (int v = 0; v < s.topology.num_vertices; ++v) options.parameter_blocks.push_back(x.data() + 3 * v);
  for (int v = 0; v < s.topology.num_vertices; ++v) options.parameter_blocks.push_back(y.data() + 3 * v);
  double cost = 0;
  std::vector<double> gradient;
  EXPECT_TRUE(problem.Evaluate(options, &cost, nullptr, &gradient, nullptr));
  const int n = 3 * s.topology.num_vertices;
  *g_undeformed = Eigen::Map<VectorXd>(gradient.data(), n);
  *g_deformed = Eigen::Map<VectorXd>(gradient.data() + n, n);
  return cost;
}

// Central differences of a function of one shape's 3m coordinates.
template <typename F>
MatrixXd CentralDifferences(const Positions& at, F f, double h) {
  Positions p = at;
  const VectorXd f0 = f(p);
  MatrixXd jacobian(f0.size(), at.size());
  for (Eigen::Index k = 0; k < at.size(); ++k) {
    const double saved = p.data()[k];
    p.data()[k] = saved + h;
    const VectorXd plus = f(p);
    p.data()[k] = saved - h;
    const VectorXd minus = f(p);
    p.data()[k] = saved;
    jacobian.col(k) = (plus - minus) / (2 * h);
  }
  return jacobian;
}

TEST(ElasticEnergy, CeresCostFunctorsAndReferenceAgree) {
  for (const Scene& s : SmallScenes()) {
    const Material material = TestMaterial();
    const EnergySplit split = ElasticEnergy(s.topology, s.undeformed, s.deformed, material);
    const reference::Derivatives ref = reference::ElasticEnergyDerivatives(
        s.topology, s.undeformed, s.deformed, material, {true, true, false, false});
    EXPECT_NEAR(split.membrane, ref.membrane, 1e-13 * ref.membrane) << s.name;
    EXPECT_NEAR(split.bending, ref.bending, 1e-13 * ref.bending) << s.name;
    EXPECT_GT(split.bending, 0.0);
    VectorXd gu, gd;
    EXPECT_NEAR(CeresGradient(s, material, &gu, &gd), ref.total, 1e-13 * ref.total) << s.name;
    // The rest-precomputed functors give the same cost.
    Positions x = s.undeformed, y = s.deformed;
    ceres::Problem problem;
    ElasticEnergyOptions options;
    options.undeformed_constant = true;
    AddElasticEnergy(&problem, s.topology, x.data(), y.data(), material, options);
    double cost = 0;
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
    EXPECT_NEAR(cost, ref.total, 1e-13 * ref.total) << s.name;
  }
}

TEST(ElasticEnergy, AutodiffGradientsMatchReferenceAndFiniteDifferences) {
  for (const Scene& s : SmallScenes()) {
    const Material material = TestMaterial();
    VectorXd gu, gd;
    CeresGradient(s, material, &gu, &gd);
    const reference::Derivatives ref = reference::ElasticEnergyDerivatives(
        s.topology, s.undeformed, s.deformed, material, {true, true, true, false});
    EXPECT_LT(MaxRelativeError(gu, ref.grad_undeformed), 1e-12) << s.name;
    EXPECT_LT(MaxRelativeError(gd, ref.grad_deformed), 1e-12) << s.name;
    auto energy_of_deformed = [&](const Positions& y) {
      return VectorXd::Constant(1, ElasticEnergy(s.topology, s.undeformed, y, material).total);
    };
    auto energy_of_undeformed = [&](const Positions& x) {
      return VectorXd::Constant(1, ElasticEnergy(s.topology, x, s.deformed, material).total);
    };
    const MatrixXd fd_d = CentralDifferences(s.deformed, energy_of_deformed, 1e-6).transpose();
    const MatrixXd fd_u = CentralDifferences(s.undeformed, energy_of_undeformed, 1e-6).transpose();
    EXPECT_LT(MaxRelativeError(fd_d, MatrixXd(gd)), 1e-7) << s.name;
    EXPECT_LT(MaxRelativeError(fd_u, MatrixXd(gu)), 1e-7) << s.name;
  }
}

TEST(ElasticEnergy, AutodiffHessiansMatchReferenceAndFiniteDifferences) {
  for (const Scene& s : SmallScenes()) {
    const Material material = TestMaterial();
    const ElasticEnergyDerivatives ad = AutodiffElasticEnergyDerivatives(s.topology, s.undeformed, s.deformed, material);
    const reference::Derivatives ref =
        reference::ElasticEnergyDerivatives(s.topology, s.undeformed, s.deformed, material);
    EXPECT_LT(MaxRelativeError(MatrixXd(ad.hess_deformed), MatrixXd(ref.hess_deformed)), 1e-11) << s.name;
    EXPECT_LT(MaxRelativeError(MatrixXd(ad.hess_undeformed), MatrixXd(ref.hess_undeformed)), 1e-11) << s.name;
    EXPECT_LT(MaxRelativeError(MatrixXd(ad.hess_mixed), MatrixXd(ref.hess_mixed)), 1e-11) << s.name;
    EXPECT_LT(MaxRelativeError(ad.grad_deformed, ref.grad_deformed), 1e-12) << s.name;
    // Both against central differences of the reference gradients: column k of
    // d(grad_s~)/ds~ is hess_deformed, of d(grad_s~)/ds is hess_mixed^T, and so on.
    auto grads = [&](const Positions& x, const Positions& y) {
      return reference::ElasticEnergyDerivatives(s.topology, x, y, material, {true, true, true, false});
    };
    const MatrixXd fd_dd = CentralDifferences(s.deformed, [&](const Positions& y) { return grads(s.undeformed, y).grad_deformed; }, 1e-6);
    const MatrixXd fd_uu = CentralDifferences(s.undeformed, [&](const Positions& x) { return grads(x, s.deformed).grad_undeformed; }, 1e-6);
    const MatrixXd fd_ud = CentralDifferences(s.deformed, [&](const Positions& y) { return grads(s.undeformed, y).grad_undeformed; }, 1e-6);
    EXPECT_LT(MaxRelativeError(fd_dd, MatrixXd(ad.hess_deformed)), 1e-6) << s.name;
    EXPECT_LT(MaxRelativeError(fd_uu, MatrixXd(ad.hess_undeformed)), 1e-6) << s.name;
    EXPECT_LT(MaxRelativeError(fd_ud, MatrixXd(ad.hess_mixed)), 1e-6) << s.name;
  }
}

TEST(ElasticEnergy, DerivativesOnShippedMeshes) {
  // The shipped hexagon and its bump, and the shipped cylinder and its twist: full
  // size, autodiff against the hand-derived reference.
  for (const auto& [base, deformed] : {std::pair<std::string, std::string>{"hexagon.obj", "hexagon_bump.obj"},
                                       {"cylinder.obj", "cylinder_twisted.obj"}}) {
    const Shape shape = LoadShape(testing::DataPath(base));
    const Positions y = LoadCompatiblePositions(testing::DataPath(deformed), shape.topology);
    const Material material = TestMaterial();
    // W[s~, s] too: the curved shape as the undeformed one.
    for (int swap = 0; swap < 2; ++swap) {
      const Positions& a = swap ? y : shape.positions;
      const Positions& b = swap ? shape.positions : y;
      const ElasticEnergyDerivatives ad = AutodiffElasticEnergyDerivatives(shape.topology, a, b, material);
      const reference::Derivatives ref = reference::ElasticEnergyDerivatives(shape.topology, a, b, material);
      EXPECT_NEAR(ad.energy.total, ref.total, 1e-12 * ref.total) << base;
      EXPECT_LT(MaxRelativeError(ad.grad_undeformed, ref.grad_undeformed), 1e-11) << base;
      EXPECT_LT(MaxRelativeError(ad.grad_deformed, ref.grad_deformed), 1e-11) << base;
      EXPECT_LT(MaxRelativeError(ad.hess_deformed, ref.hess_deformed), 1e-10) << base;
      EXPECT_LT(MaxRelativeError(ad.hess_undeformed, ref.hess_undeformed), 1e-10) << base;
      EXPECT_LT(MaxRelativeError(ad.hess_mixed, ref.hess_mixed), 1e-10) << base;
    }
  }
}

TEST(ElasticEnergy, InvariantUnderRigidMotionsOfEitherArgument) {
  std::mt19937 rng(3);
  for (const Scene& s : SmallScenes()) {
    const Material material = TestMaterial();
    const double w = ElasticEnergy(s.topology, s.undeformed, s.deformed, material).total;
    for (int trial = 0; trial < 3; ++trial) {
      EXPECT_NEAR(ElasticEnergy(s.topology, testing::RandomRigidMotion(s.undeformed, &rng), s.deformed, material).total, w, 1e-11 * w);
      EXPECT_NEAR(ElasticEnergy(s.topology, s.undeformed, testing::RandomRigidMotion(s.deformed, &rng), material).total, w, 1e-11 * w);
    }
  }
}

TEST(ElasticEnergy, ZeroWithZeroGradientAtIdentity) {
  for (const Scene& s : SmallScenes()) {
    const Material material = TestMaterial();
    Scene same = s;
    same.deformed = s.undeformed;
    VectorXd gu, gd;
    EXPECT_LT(CeresGradient(same, material, &gu, &gd), 1e-28);
    EXPECT_LT(gu.cwiseAbs().maxCoeff(), 1e-13);
    EXPECT_LT(gd.cwiseAbs().maxCoeff(), 1e-13);
    // A rigidly moved copy is an identity too.
    std::mt19937 rng(5);
    EXPECT_LT(ElasticEnergy(s.topology, s.undeformed, testing::RandomRigidMotion(s.undeformed, &rng), material).total, 1e-24);
  }
}

// Eigenvalues of the metric Hess_2 W[s, .] at s, from the Gauss-Newton matrix J^T J of
// the Ceres problem (exact there, all residuals vanish), ascending.
VectorXd MetricEigenvalues(const Topology& topology, const Positions& shape, const Material& material, MatrixXd* hessian) {
  Positions x = shape, y = shape;
  ceres::Problem problem;
  ElasticEnergyOptions options;
  options.undeformed_constant = true;
  AddElasticEnergy(&problem, topology, x.data(), y.data(), material, options);
  ceres::Problem::EvaluateOptions eval;
  for (int v = 0; v < topology.num_vertices; ++v) eval.parameter_blocks.push_back(y.data() + 3 * v);
  ceres::CRSMatrix jacobian;
  problem.Evaluate(eval, nullptr, nullptr, nullptr, &jacobian);
  MatrixXd j = MatrixXd::Zero(jacobian.num_rows, jacobian.num_cols);
  for (int r = 0; r < jacobian.num_rows; ++r)
    for (int k = jacobian.rows[r]; k < jacobian.rows[r + 1]; ++k) j(r, jacobian.cols[k]) = jacobian.values[k];
  *hessian = j.transpose() * j;
  return Eigen::SelfAdjointEigenSolver<MatrixXd>(*hessian).eigenvalues();
}

TEST(ElasticEnergy, MetricKernelIsExactlyTheRigidMotions) {
  // Theorem 2: the Hessian of W[s, .] at s is positive semi-definite and its kernel is
  // the 6 infinitesimal rigid motions, on a closed mesh and on meshes with boundary
  // (curved and flat).
  std::mt19937 rng(11);
  const TriangleMesh sphere = MakeSphere(1);
  const TriangleMesh plate = MakePlate(5, 4);
  const TriangleMesh cylinder = MakeCylinder(8, 3);
  const std::vector<std::pair<std::string, TriangleMesh>> meshes = {
      {"closed sphere", {testing::Perturb(sphere.vertices, 0.03, &rng), sphere.faces}},
      {"curved plate", {testing::Perturb(BendPlate(plate.vertices, 1.0, 0.6), 0.03, &rng), plate.faces}},
      {"flat plate", {plate.vertices, plate.faces}},
      {"open cylinder", {cylinder.vertices, cylinder.faces}}};
  for (const auto& [name, mesh] : meshes) {
    const Topology topology = Topology::FromFaces(mesh.faces, mesh.vertices.rows());
    MatrixXd hessian;
    const VectorXd ev = MetricEigenvalues(topology, mesh.vertices, Material{1.0, 1.0, 1e-2}, &hessian);
    const double largest = ev.maxCoeff();
    EXPECT_GT(ev.minCoeff(), -1e-12 * largest) << name;
    for (int i = 0; i < 6; ++i) EXPECT_LT(std::abs(ev[i]), 1e-12 * largest) << name << " eigenvalue " << i;
    EXPECT_GT(ev[6], 1e-7 * largest) << name << ": a seventh zero eigenvalue";
    // The kernel contains the rigid motions: translations and rotations x -> w x p.
    for (int axis = 0; axis < 3; ++axis) {
      VectorXd translation = VectorXd::Zero(mesh.vertices.size()), rotation = translation;
      Eigen::Vector3d w = Eigen::Vector3d::Unit(axis);
      for (Eigen::Index v = 0; v < mesh.vertices.rows(); ++v) {
        translation[3 * v + axis] = 1.0;
        rotation.segment<3>(3 * v) = w.cross(Eigen::Vector3d(mesh.vertices.row(v)));
      }
      EXPECT_LT((hessian * translation).norm(), 1e-12 * largest * translation.norm()) << name;
      EXPECT_LT((hessian * rotation).norm(), 1e-12 * largest * rotation.norm()) << name;
    }
    // The hand-derived Hessian is the same matrix.
    const reference::Derivatives ref =
        reference::ElasticEnergyDerivatives(topology, mesh.vertices, mesh.vertices, Material{1.0, 1.0, 1e-2});
    EXPECT_LT(MaxRelativeError(hessian, MatrixXd(ref.hess_deformed)), 1e-11) << name;
  }
}

// The faces' regression, on the third-party faces and on the shipped face alike: the
// energy of the Ceres functors against the hand-derived reference, Ceres' gradients
// against the reference's. Returns the energy.
EnergySplit ExpectFaceEnergyMatchesReference(const std::string& neutral, const std::string& smile) {
  const Shape shape = LoadShape(neutral);
  const Positions y = LoadCompatiblePositions(smile, shape.topology);
  const Material material{1.0, 1.0, 1.0 / 3.0};
  const EnergySplit split = ElasticEnergy(shape.topology, shape.positions, y, material);
  const reference::Derivatives ref =
      reference::ElasticEnergyDerivatives(shape.topology, shape.positions, y, material, {true, true, true, false});
  EXPECT_NEAR(split.total, ref.total, 1e-12 * ref.total);
  VectorXd gu, gd;
  Scene scene{"faces", shape.topology, shape.positions, y};
  CeresGradient(scene, material, &gu, &gd);
  EXPECT_LT(MaxRelativeError(gd, ref.grad_deformed), 1e-10);
  EXPECT_LT(MaxRelativeError(gu, ref.grad_undeformed), 1e-10);
  return split;
}

TEST(ElasticEnergy, FacesFromSharedDataIfPresent) {
  const std::string neutral = testing::SharedDataPath("faces/neutral.ply");
  const std::string smile = testing::SharedDataPath("faces/smile.ply");
  if (neutral.empty() || smile.empty()) GTEST_SKIP() << "../shared/data/faces absent: skipping the face meshes";
  ExpectFaceEnergyMatchesReference(neutral, smile);
}

TEST(ElasticEnergy, ShippedFaceMatchesReferenceValues) {
  // The faces' regression on the project's own face (data/face.obj, face_smile.obj),
  // which a clean clone has. The recorded values are what
  //   build/shellspace energy data/face.obj data/face_smile.obj --bending-weight 0.33333333333333331 --json
  // prints (17 significant digits). The energy is a fixed sum of element terms (only
  // its order of summation may change, with the threads), so they hold to 1e-12.
  const std::string neutral = testing::DataPath("face.obj"), smile = testing::DataPath("face_smile.obj");
  const EnergySplit split = ExpectFaceEnergyMatchesReference(neutral, smile);
  EXPECT_NEAR(split.membrane, 63.43991425056637, 1e-12 * 63.43991425056637);
  EXPECT_NEAR(split.bending, 1.5405154417209868, 1e-12 * 1.5405154417209868);
  EXPECT_NEAR(split.total, 64.98042969228736, 1e-12 * 64.98042969228736);
  // Both gradients against central differences of the functors' energy along random
  // directions (a full difference Jacobian of 2 x 1407 coordinates is slower and
  // checks nothing more on a smooth energy).
  const Shape shape = LoadShape(neutral);
  const Positions y = LoadCompatiblePositions(smile, shape.topology);
  const Material material{1.0, 1.0, 1.0 / 3.0};
  const reference::Derivatives ref =
      reference::ElasticEnergyDerivatives(shape.topology, shape.positions, y, material, {true, true, true, false});
  std::mt19937 rng(19);
  for (int trial = 0; trial < 4; ++trial) {
    const Positions direction = testing::Perturb(Positions::Zero(y.rows(), 3), 1.0, &rng);
    const VectorXd d = Eigen::Map<const VectorXd>(direction.data(), direction.size());
    auto energy = [&](double t, bool of_deformed) {
      const Positions x_t = of_deformed ? shape.positions : Positions(shape.positions + t * direction);
      const Positions y_t = of_deformed ? Positions(y + t * direction) : y;
      return ElasticEnergy(shape.topology, x_t, y_t, material).total;
    };
    const double h = 1e-4;  // of edges about 3: truncation and rounding errors below 1e-9
    for (bool of_deformed : {false, true}) {
      const double fd = (energy(h, of_deformed) - energy(-h, of_deformed)) / (2 * h);
      const VectorXd& g = of_deformed ? ref.grad_deformed : ref.grad_undeformed;
      EXPECT_NEAR(fd, g.dot(d), 1e-8 * g.norm() * d.norm()) << "trial " << trial << (of_deformed ? " deformed" : " undeformed");
    }
  }
}

}  // namespace
}  // namespace shellspace
