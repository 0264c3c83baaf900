// Block-preconditioned conjugate gradients (src/linalg/block_pcg.h): the product with
// a matrix given by its upper triangle, the block-Jacobi preconditioner (whole blocks
// and blocks split in halves across threads), convergence to the forcing residual, the
// truncation at negative curvature, and the backtracking line search's step sequence
// (src/solvers/line_search.h).
#include "linalg/block_pcg.h"
#include "solvers/line_search.h"

#include <cmath>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <gtest/gtest.h>

namespace shellspace {
namespace {

using internal::BlockPcg;
using internal::CgResult;

// A random sparse symmetric positive definite matrix (diagonally dominant), n x n.
Eigen::MatrixXd RandomSpd(int n, double coupling, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < std::min(n, i + 7); ++j) a(i, j) = a(j, i) = coupling * u(rng);
  for (int i = 0; i < n; ++i) a(i, i) = a.row(i).cwiseAbs().sum() + 0.5;
  return a;
}

Eigen::SparseMatrix<double> UpperOf(const Eigen::MatrixXd& a) {
  const Eigen::SparseMatrix<double> full = a.sparseView();
  return full.triangularView<Eigen::Upper>();
}

// Dense Cholesky factors of the diagonal blocks, applied in halves.
struct BlockFactors {
  BlockFactors(const Eigen::MatrixXd& a, const std::vector<int>& offsets) : offsets(offsets) {
    for (std::size_t b = 0; b + 1 < offsets.size(); ++b) {
      const int n = offsets[b + 1] - offsets[b];
      factors.emplace_back(Eigen::MatrixXd(a.block(offsets[b], offsets[b], n, n)).llt().matrixL());
    }
  }
  BlockPcg::HalfSolve forward() const {
    return [this](int b, double* v) {
      Eigen::Map<Eigen::VectorXd> x(v, factors[b].rows());
      factors[b].triangularView<Eigen::Lower>().solveInPlace(x);
    };
  }
  BlockPcg::HalfSolve backward() const {
    return [this](int b, double* v) {
      Eigen::Map<Eigen::VectorXd> x(v, factors[b].rows());
      factors[b].transpose().triangularView<Eigen::Upper>().solveInPlace(x);
    };
  }
  std::vector<int> offsets;
  std::vector<Eigen::MatrixXd> factors;
};

TEST(BlockPcg, MultipliesByTheSymmetricMatrixOfAnUpperTriangle) {
  const int n = 3000;  // enough columns for several threads
  const Eigen::MatrixXd a = RandomSpd(n, 1.0, 1);
  const Eigen::VectorXd p = Eigen::VectorXd::LinSpaced(n, -1.0, 2.0);
  for (int threads : {1, 2, 3}) {
    const BlockPcg pcg({0, n}, threads);
    EXPECT_LE((pcg.Multiply(UpperOf(a), p) - a * p).cwiseAbs().maxCoeff(), 1e-12 * (a * p).cwiseAbs().maxCoeff());
  }
}

TEST(BlockPcg, PreconditionerSolvesEachBlockWholeOrInHalves) {
  const std::vector<int> offsets = {0, 40, 95, 130};
  const Eigen::MatrixXd a = RandomSpd(130, 1.0, 2);
  const BlockFactors factors(a, offsets);
  const Eigen::VectorXd r = Eigen::VectorXd::LinSpaced(130, 1.0, -3.0);
  Eigen::VectorXd expected(130);
  for (int b = 0; b < 3; ++b) {
    const int n = offsets[b + 1] - offsets[b];
    expected.segment(offsets[b], n) = Eigen::MatrixXd(a.block(offsets[b], offsets[b], n, n)).llt().solve(r.segment(offsets[b], n));
  }
  // Two threads: block 2 is solved in halves by both.
  for (int threads : {1, 2, 3, 8}) {
    const BlockPcg pcg(offsets, threads);
    const Eigen::VectorXd z = pcg.Precondition(r, factors.forward(), factors.backward());
    EXPECT_LE((z - expected).cwiseAbs().maxCoeff(), 1e-12) << threads << " threads";
  }
}

TEST(BlockPcg, ConvergesToTheForcingResidual) {
  const std::vector<int> offsets = {0, 200, 400, 600};
  const Eigen::MatrixXd a = RandomSpd(600, 1.0, 3);
  const BlockFactors factors(a, offsets);
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(600, -2.0, 1.0);
  for (double forcing : {1e-3, 1e-10}) {
    const BlockPcg pcg(offsets, 2);
    CgResult result;
    const Eigen::VectorXd x = pcg.Solve(UpperOf(a), b, forcing, 1000, factors.forward(), factors.backward(), &result);
    EXPECT_TRUE(result.reached);
    EXPECT_FALSE(result.negative_curvature);
    EXPECT_GT(result.iterations, 0);
    EXPECT_LE((b - a * x).norm(), forcing * b.norm() * (1 + 1e-8));
  }
  // An iteration budget too small for the residual: not reached.
  const BlockPcg pcg(offsets, 2);
  CgResult result;
  pcg.Solve(UpperOf(a), b, 1e-14, 1, factors.forward(), factors.backward(), &result);
  EXPECT_FALSE(result.reached);
  EXPECT_EQ(result.iterations, 1);
}

TEST(BlockPcg, StopsAtNegativeCurvatureWithThePreconditionedSteepestDescentStep) {
  // Positive definite blocks, indefinite whole: strong coupling between the blocks.
  const int n = 20;
  Eigen::MatrixXd a = Eigen::MatrixXd::Identity(n, n);
  for (int i = 0; i < 10; ++i) a(i, i + 10) = a(i + 10, i) = 3.0;
  const std::vector<int> offsets = {0, 10, 20};
  const BlockFactors factors(a, offsets);
  Eigen::VectorXd b = Eigen::VectorXd::Ones(n);
  b.tail(10).setConstant(-1.0);  // b^T A b < 0
  const BlockPcg pcg(offsets, 2);
  CgResult result;
  const Eigen::VectorXd x = pcg.Solve(UpperOf(a), b, 1e-10, 100, factors.forward(), factors.backward(), &result);
  EXPECT_TRUE(result.negative_curvature);
  EXPECT_FALSE(result.reached);
  EXPECT_EQ(result.iterations, 1);
  EXPECT_LE((x - b).cwiseAbs().maxCoeff(), 1e-15);  // M = I here
  EXPECT_GT(b.dot(x), 0.0);                         // a descent direction for 1/2 x^T A x - b^T x
}

TEST(LineSearch, HalvesUntilAcceptedOrBelowTheMinimumStep) {
  std::vector<double> tried;
  const double accepted = internal::Backtrack(1e-12, [&](double alpha) {
    tried.push_back(alpha);
    return alpha <= 0.125;
  });
  EXPECT_EQ(accepted, 0.125);
  EXPECT_EQ(tried, (std::vector<double>{1.0, 0.5, 0.25, 0.125}));
  int trials = 0;
  EXPECT_EQ(internal::Backtrack(1e-12, [&](double) { return ++trials, false; }), 0.0);
  EXPECT_EQ(trials, 40);  // 2^-39 >= 1e-12 > 2^-40
  trials = 0;
  internal::Backtrack(std::ldexp(1.0, -20), [&](double) { return ++trials, false; });
  EXPECT_EQ(trials, 21);
}

TEST(LineSearch, SufficientDecreaseRejectsTheBarrierAndAcceptsWithinTheSlack) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_FALSE(internal::SufficientDecrease(inf, 1.0, -1.0, 1.0, 0.0));
  EXPECT_FALSE(internal::SufficientDecrease(std::nan(""), 1.0, -1.0, 1.0, 0.0));
  EXPECT_TRUE(internal::SufficientDecrease(1.0 - 2e-4, 1.0, -1.0, 1.0, 0.0));
  EXPECT_FALSE(internal::SufficientDecrease(1.0 - 0.5e-4, 1.0, -1.0, 1.0, 0.0));
  // A step that does not lower the value but stays within its rounding.
  const double value = 1e3;
  EXPECT_TRUE(internal::SufficientDecrease(value, value, -1e-20, 1.0, internal::RoundingSlack(value)));
  EXPECT_FALSE(internal::SufficientDecrease(value * (1 + 1e-10), value, -1e-20, 1.0, internal::RoundingSlack(value)));
}

}  // namespace
}  // namespace shellspace
