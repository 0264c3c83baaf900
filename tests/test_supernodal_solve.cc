// The parallel supernodal triangular solve (src/linalg/supernodal_solve.h): against
// cholmod_solve2(CHOLMOD_A) and the residual, for AMD, METIS and natural orderings,
// several trees, trivial and single-supernode factors, a refactorization after
// construction, and the library's rest Hessian; the same bits for any thread count.
#include "linalg/supernodal_solve.h"

#include <algorithm>
#include <cmath>
#include <ostream>
#include <random>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <cholmod.h>
#include <gtest/gtest.h>

#include "shellspace/extrapolation.h"
#include "shellspace/material.h"
#include "shellspace/metric.h"
#include "shellspace/procedural.h"
#include "shellspace/topology.h"

namespace shellspace {
namespace {

using Sparse = Eigen::SparseMatrix<double, Eigen::ColMajor, int>;
using internal::SupernodalSolver;

// A symmetric matrix on a grid of nx x ny nodes (3 unknowns each, 8-neighbour coupling):
// off-diagonal blocks -B with B random SPD, diagonal blocks random SPD plus the row's
// absolute off-diagonal sum: diagonally dominant, so SPD. `node(i, j)` numbers the nodes
// (within a larger matrix for the block-diagonal and interleaved layouts).
template <typename Node>
void AddGrid(int nx, int ny, const Node& node, std::mt19937* rng, std::vector<Eigen::Triplet<double>>* entries) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  auto random_spd = [&] {
    Eigen::Matrix3d m;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) m(r, c) = u(*rng);
    return Eigen::Matrix3d(m * m.transpose() / 3.0 + 0.1 * Eigen::Matrix3d::Identity());
  };
  std::vector<Eigen::Vector3d> dominance(nx * ny, Eigen::Vector3d::Zero());
  auto block = [&](int a, int b, const Eigen::Matrix3d& m) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) entries->emplace_back(3 * a + r, 3 * b + c, m(r, c));
  };
  for (int i = 0; i < nx; ++i) {
    for (int j = 0; j < ny; ++j) {
      for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{0, 1}, std::pair{1, 1}, std::pair{1, -1}}) {
        if (i + di >= nx || j + dj < 0 || j + dj >= ny) continue;
        const Eigen::Matrix3d b = random_spd();
        block(node(i, j), node(i + di, j + dj), -b);
        block(node(i + di, j + dj), node(i, j), -b);
        dominance[i * ny + j] += b.cwiseAbs().rowwise().sum();
        dominance[(i + di) * ny + j + dj] += b.cwiseAbs().rowwise().sum();
      }
    }
  }
  for (int i = 0; i < nx; ++i)
    for (int j = 0; j < ny; ++j)
      block(node(i, j), node(i, j), random_spd() + Eigen::Matrix3d(dominance[i * ny + j].asDiagonal()));
}

Sparse FromEntries(int size, const std::vector<Eigen::Triplet<double>>& entries) {
  Sparse a(size, size);
  a.setFromTriplets(entries.begin(), entries.end());
  a.makeCompressed();
  return a;
}

Sparse Grid(int nx, int ny, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<Eigen::Triplet<double>> entries;
  AddGrid(nx, ny, [ny](int i, int j) { return i * ny + j; }, &rng, &entries);
  return FromEntries(3 * nx * ny, entries);
}

// A CHOLMOD view (no copy) of a, both triangles stored: CHOLMOD reads the lower one.
cholmod_sparse View(const Sparse& a) {
  cholmod_sparse view{};
  view.nrow = view.ncol = a.rows();
  view.nzmax = a.nonZeros();
  view.p = const_cast<int*>(a.outerIndexPtr());
  view.i = const_cast<int*>(a.innerIndexPtr());
  view.x = const_cast<double*>(a.valuePtr());
  view.stype = -1;
  view.itype = CHOLMOD_INT;
  view.xtype = CHOLMOD_REAL;
  view.dtype = CHOLMOD_DOUBLE;
  view.sorted = 1;
  view.packed = 1;
  return view;
}

// CHOLMOD's supernodal LL^T with one ordering method, kept for the test's solves.
class Cholesky {
 public:
  Cholesky(int ordering, bool postorder) {
    cholmod_start(&common_);
    common_.print = 0;
    common_.supernodal = CHOLMOD_SUPERNODAL;
    common_.final_asis = 1;
    common_.nmethods = 1;
    common_.method[0].ordering = ordering;
    common_.postorder = postorder;
  }
  Cholesky(const Cholesky&) = delete;
  Cholesky& operator=(const Cholesky&) = delete;
  ~Cholesky() {
    cholmod_free_dense(&x_, &common_);
    cholmod_free_dense(&y_, &common_);
    cholmod_free_dense(&e_, &common_);
    if (factor_ != nullptr) cholmod_free_factor(&factor_, &common_);
    cholmod_finish(&common_);
  }

  // Analyses (the first time) and factorizes a.
  void Factorize(const Sparse& a) {
    cholmod_sparse view = View(a);
    if (factor_ == nullptr) factor_ = cholmod_analyze(&view, &common_);
    ASSERT_NE(factor_, nullptr);
    ASSERT_TRUE(cholmod_factorize(&view, factor_, &common_));
    ASSERT_EQ(common_.status, CHOLMOD_OK);
    ASSERT_EQ(factor_->minor, factor_->n);
    ASSERT_TRUE(factor_->is_super);
  }

  // cholmod_solve2(CHOLMOD_A), its workspaces kept.
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) {
    cholmod_dense rhs{};
    rhs.nrow = rhs.d = rhs.nzmax = b.size();
    rhs.ncol = 1;
    rhs.x = const_cast<double*>(b.data());
    rhs.xtype = CHOLMOD_REAL;
    rhs.dtype = CHOLMOD_DOUBLE;
    EXPECT_TRUE(cholmod_solve2(CHOLMOD_A, factor_, &rhs, nullptr, &x_, nullptr, &y_, &e_, &common_));
    return Eigen::Map<const Eigen::VectorXd>(static_cast<const double*>(x_->x), b.size());
  }

  const cholmod_factor* factor() const { return factor_; }

 private:
  cholmod_common common_;
  cholmod_factor* factor_ = nullptr;
  cholmod_dense *x_ = nullptr, *y_ = nullptr, *e_ = nullptr;
};

Eigen::VectorXd RandomVector(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = u(rng);
  return b;
}

Eigen::VectorXd SolveWith(SupernodalSolver* solver, const Eigen::VectorXd& b) {
  Eigen::VectorXd x(b.size());
  solver->Solve(b.data(), x.data());
  return x;
}

// Solves with 1 to 4 threads: each agrees with cholmod_solve2 and has a small residual,
// all bitwise equal. Returns the largest thread count the split used.
int ExpectSolvesMatch(const Sparse& a, Cholesky* cholesky, unsigned seed) {
  const Eigen::VectorXd b = RandomVector(a.rows(), seed);
  const Eigen::VectorXd reference = cholesky->Solve(b);
  Eigen::VectorXd serial;
  int threads_used = 0;
  for (int threads = 1; threads <= 4; ++threads) {
    SupernodalSolver solver(cholesky->factor(), threads);
    EXPECT_LE(solver.split().threads, threads);
    threads_used = std::max(threads_used, solver.split().threads);
    const Eigen::VectorXd x = SolveWith(&solver, b);
    EXPECT_LE((x - reference).norm(), 1e-13 * reference.norm()) << threads << " threads";
    EXPECT_LE((a * x - b).norm(), 1e-12 * b.norm()) << threads << " threads";
    if (threads == 1) {
      EXPECT_EQ(solver.split().threads, 1);
      serial = x;
    } else {
      EXPECT_EQ((x - serial).cwiseAbs().maxCoeff(), 0.0) << threads << " threads";
    }
    // Again with the same solver: the workspaces are reused.
    EXPECT_EQ((SolveWith(&solver, b) - x).cwiseAbs().maxCoeff(), 0.0);
  }
  return threads_used;
}

struct Ordering {
  int method;
  bool postorder;
};

void PrintTo(const Ordering& o, std::ostream* os) {
  *os << "method " << o.method << (o.postorder ? ", postordered" : ", not postordered");
}

class SupernodalSolveOrdering : public ::testing::TestWithParam<Ordering> {};

TEST_P(SupernodalSolveOrdering, GridMatchesCholmodForAnyThreadCount) {
  const Sparse a = Grid(26, 21, 1);
  Cholesky cholesky(GetParam().method, GetParam().postorder);
  cholesky.Factorize(a);
  const bool postordered = GetParam().method == CHOLMOD_NATURAL && GetParam().postorder;
  ASSERT_EQ(cholesky.factor()->ordering, postordered ? CHOLMOD_POSTORDERED : GetParam().method);
  EXPECT_GT(cholesky.factor()->nsuper, 50u);
  const int threads = ExpectSolvesMatch(a, &cholesky, 2);
  // Fill-reducing orderings give a tree that splits.
  if (GetParam().method != CHOLMOD_NATURAL) EXPECT_GE(threads, 2);
}

INSTANTIATE_TEST_SUITE_P(Orderings, SupernodalSolveOrdering,
                         ::testing::Values(Ordering{CHOLMOD_AMD, true}, Ordering{CHOLMOD_METIS, true},
                                           Ordering{CHOLMOD_NESDIS, true}, Ordering{CHOLMOD_NATURAL, true},
                                           Ordering{CHOLMOD_NATURAL, false}, Ordering{CHOLMOD_AMD, false}));

TEST(SupernodalSolve, BlockDiagonalMatrixHasSeveralTrees) {
  std::mt19937 rng(3);
  std::vector<Eigen::Triplet<double>> entries;
  int offset = 0;
  for (const auto& [nx, ny] : {std::pair{9, 7}, std::pair{12, 5}, std::pair{4, 4}, std::pair{10, 10}}) {
    AddGrid(nx, ny, [offset, ny = ny](int i, int j) { return offset + i * ny + j; }, &rng, &entries);
    offset += nx * ny;
  }
  const Sparse a = FromEntries(3 * offset, entries);
  for (const int method : {CHOLMOD_AMD, CHOLMOD_NATURAL}) {
    Cholesky cholesky(method, true);
    cholesky.Factorize(a);
    EXPECT_GE(ExpectSolvesMatch(a, &cholesky, 4), 2);
  }
}

// Two grids whose nodes alternate: in the natural order without postordering, two
// trees whose supernodes interleave (no subtree is a contiguous range).
TEST(SupernodalSolve, InterleavedTreesInNaturalOrder) {
  std::mt19937 rng(5);
  std::vector<Eigen::Triplet<double>> entries;
  AddGrid(14, 3, [](int i, int j) { return 2 * (i * 3 + j); }, &rng, &entries);
  AddGrid(14, 3, [](int i, int j) { return 2 * (i * 3 + j) + 1; }, &rng, &entries);
  const Sparse a = FromEntries(3 * 2 * 14 * 3, entries);
  Cholesky cholesky(CHOLMOD_NATURAL, false);
  cholesky.Factorize(a);
  EXPECT_GE(ExpectSolvesMatch(a, &cholesky, 6), 2);
}

TEST(SupernodalSolve, OneByOne) {
  Sparse a(1, 1);
  a.insert(0, 0) = 4.0;
  a.makeCompressed();
  Cholesky cholesky(CHOLMOD_NATURAL, true);
  cholesky.Factorize(a);
  for (int threads = 1; threads <= 3; ++threads) {
    SupernodalSolver solver(cholesky.factor(), threads);
    EXPECT_EQ(solver.split().threads, 1);
    double x = 0.0;
    const double b = 2.0;
    solver.Solve(&b, &x);
    EXPECT_DOUBLE_EQ(x, 0.5);
  }
}

TEST(SupernodalSolve, DenseMatrixIsOneSupernode) {
  const int n = 43;  // blocks of four columns and a remainder
  const Eigen::MatrixXd m = Eigen::MatrixXd(RandomVector(n * n, 7).reshaped(n, n));
  const Eigen::MatrixXd dense = m * m.transpose() + n * Eigen::MatrixXd::Identity(n, n);
  const Sparse a = dense.sparseView();
  for (const int method : {CHOLMOD_AMD, CHOLMOD_NATURAL}) {
    Cholesky cholesky(method, true);
    cholesky.Factorize(a);
    ASSERT_EQ(cholesky.factor()->nsuper, 1u);
    EXPECT_EQ(ExpectSolvesMatch(a, &cholesky, 8), 1);
  }
}

TEST(SupernodalSolve, RefactorizationAfterConstructionIsHonored) {
  const Sparse a = Grid(20, 20, 9), other = Grid(20, 20, 10);  // the same pattern
  Cholesky cholesky(CHOLMOD_METIS, true);
  cholesky.Factorize(a);
  SupernodalSolver serial(cholesky.factor(), 1), parallel(cholesky.factor(), 2);
  ASSERT_EQ(parallel.split().threads, 2);
  const Eigen::VectorXd b = RandomVector(a.rows(), 11);
  cholesky.Factorize(other);
  const Eigen::VectorXd reference = cholesky.Solve(b);
  for (SupernodalSolver* solver : {&serial, &parallel}) {
    const Eigen::VectorXd x = SolveWith(solver, b);
    EXPECT_LE((x - reference).norm(), 1e-13 * reference.norm());
    EXPECT_LE((other * x - b).norm(), 1e-12 * b.norm());
    EXPECT_GT((a * x - b).norm(), 1e-3 * b.norm());  // not the old factor's solution
  }
}

TEST(SupernodalSolve, SolutionMayOverwriteTheRightHandSide) {
  const Sparse a = Grid(15, 12, 12);
  Cholesky cholesky(CHOLMOD_AMD, true);
  cholesky.Factorize(a);
  SupernodalSolver solver(cholesky.factor(), 2);
  const Eigen::VectorXd b = RandomVector(a.rows(), 13);
  Eigen::VectorXd x = b;
  solver.Solve(x.data(), x.data());
  EXPECT_EQ((x - SolveWith(&solver, b)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(SupernodalSolve, RejectsASimplicialFactor) {
  const Sparse a = Grid(5, 5, 14);
  cholmod_common common;
  cholmod_start(&common);
  common.print = 0;
  common.supernodal = CHOLMOD_SIMPLICIAL;
  cholmod_sparse view = View(a);
  cholmod_factor* factor = cholmod_analyze(&view, &common);
  ASSERT_NE(factor, nullptr);
  ASSERT_TRUE(cholmod_factorize(&view, factor, &common));
  EXPECT_THROW(SupernodalSolver(factor, 2), Error);
  cholmod_free_factor(&factor, &common);
  cholmod_finish(&common);
}

// The library's metric (RestHessian, singular on the rigid motions, regularized) of a
// bent plate.
TEST(SupernodalSolve, RegularizedRestHessianOfAPlate) {
  const TriangleMesh plate = MakePlate(14, 12);
  const Topology topology = Topology::FromFaces(plate.faces, plate.vertices.rows());
  const Positions shape = BendPlate(plate.vertices, 0.6, 0.2);
  Sparse a = RestHessian(topology, shape, Material{1.0, 1.0, 1e-3 / 3.0});
  double max_diagonal = 0.0;
  for (int k = 0; k < a.rows(); ++k) max_diagonal = std::max(max_diagonal, a.coeff(k, k));
  Sparse identity(a.rows(), a.cols());
  identity.setIdentity();
  a = a + 1e-3 * max_diagonal * identity;
  a.makeCompressed();
  ASSERT_LE((Sparse(a.transpose()) - a).norm(), 1e-12 * a.norm());
  for (const int method : {CHOLMOD_AMD, CHOLMOD_METIS}) {
    Cholesky cholesky(method, true);
    cholesky.Factorize(a);
    const Eigen::VectorXd b = RandomVector(a.rows(), 15);
    const Eigen::VectorXd reference = cholesky.Solve(b);
    for (int threads = 1; threads <= 2; ++threads) {
      SupernodalSolver solver(cholesky.factor(), threads);
      const Eigen::VectorXd x = SolveWith(&solver, b);
      EXPECT_LE((x - reference).norm(), 1e-13 * reference.norm());
      EXPECT_LE((a * x - b).norm(), 1e-10 * b.norm());
      if (threads == 2) EXPECT_EQ(solver.split().threads, 2);
    }
  }
}

}  // namespace
}  // namespace shellspace
