// The parallel supernodal triangular solve (src/linalg/supernodal_solve.h): against
// cholmod_solve2(CHOLMOD_A) and the residual, for AMD, METIS and natural orderings,
// several trees, trivial and single-supernode factors, a refactorization after
// construction, and the library's rest Hessian; the same bits for any thread count.
// The factorization layer around it (src/linalg/supernodal_cholesky.h,
// fill_ordering.h): solves in halves, shifts, indefinite matrices, refactorizations on
// a kept analysis, an analysis copied for another matrix of the pattern, a diagonal
// block factorized in place from a larger matrix, and a matrix
// put in a postordered fill-reducing order by the caller.
#include "linalg/supernodal_solve.h"
#include "linalg/supernodal_cholesky.h"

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
using internal::CholeskyOrdering;
using internal::CholmodOrdering;
using internal::StoredTriangle;
using internal::SupernodalCholesky;
using internal::SupernodalSolver;
using internal::SymmetricView;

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

// The layer's supernodal LL^T (linalg/supernodal_cholesky.h) with one ordering method,
// kept for the test's solves; a viewed with both triangles stored, the lower one read.
class Cholesky {
 public:
  Cholesky(CholeskyOrdering ordering, bool postorder) : cholesky_({ordering, postorder}) {}

  // Analyses (the first time) and factorizes a.
  void Factorize(const Sparse& a) {
    const cholmod_sparse view = SymmetricView(a, StoredTriangle::kLower);
    if (!cholesky_.analyzed()) ASSERT_TRUE(cholesky_.Analyze(view));
    ASSERT_NE(factor(), nullptr);
    ASSERT_TRUE(cholesky_.Factorize(view));
    ASSERT_EQ(cholesky_.context()->get()->status, CHOLMOD_OK);
    ASSERT_EQ(factor()->minor, factor()->n);
    ASSERT_TRUE(factor()->is_super);
  }

  // cholmod_solve2(CHOLMOD_A), its workspaces kept.
  Eigen::VectorXd Solve(const Eigen::VectorXd& b) {
    Eigen::VectorXd x(b.size());
    cholesky_.Solve(b.data(), x.data());
    return x;
  }

  const cholmod_factor* factor() const { return cholesky_.factor(); }
  SupernodalCholesky& layer() { return cholesky_; }

 private:
  SupernodalCholesky cholesky_;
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
  CholeskyOrdering method;
  bool postorder;
};

void PrintTo(const Ordering& o, std::ostream* os) {
  *os << "method " << CholmodOrdering(o.method) << (o.postorder ? ", postordered" : ", not postordered");
}

class SupernodalSolveOrdering : public ::testing::TestWithParam<Ordering> {};

TEST_P(SupernodalSolveOrdering, GridMatchesCholmodForAnyThreadCount) {
  const Sparse a = Grid(26, 21, 1);
  Cholesky cholesky(GetParam().method, GetParam().postorder);
  cholesky.Factorize(a);
  const bool postordered = GetParam().method == CholeskyOrdering::kNatural && GetParam().postorder;
  ASSERT_EQ(cholesky.factor()->ordering, postordered ? CHOLMOD_POSTORDERED : CholmodOrdering(GetParam().method));
  EXPECT_GT(cholesky.factor()->nsuper, 50u);
  const int threads = ExpectSolvesMatch(a, &cholesky, 2);
  // Fill-reducing orderings give a tree that splits.
  if (GetParam().method != CholeskyOrdering::kNatural) EXPECT_GE(threads, 2);
}

INSTANTIATE_TEST_SUITE_P(Orderings, SupernodalSolveOrdering,
                         ::testing::Values(Ordering{CholeskyOrdering::kAmd, true}, Ordering{CholeskyOrdering::kMetis, true},
                                           Ordering{CholeskyOrdering::kNestedDissection, true},
                                           Ordering{CholeskyOrdering::kNatural, true},
                                           Ordering{CholeskyOrdering::kNatural, false},
                                           Ordering{CholeskyOrdering::kAmd, false}));

TEST(SupernodalSolve, BlockDiagonalMatrixHasSeveralTrees) {
  std::mt19937 rng(3);
  std::vector<Eigen::Triplet<double>> entries;
  int offset = 0;
  for (const auto& [nx, ny] : {std::pair{9, 7}, std::pair{12, 5}, std::pair{4, 4}, std::pair{10, 10}}) {
    AddGrid(nx, ny, [offset, ny = ny](int i, int j) { return offset + i * ny + j; }, &rng, &entries);
    offset += nx * ny;
  }
  const Sparse a = FromEntries(3 * offset, entries);
  for (const CholeskyOrdering method : {CholeskyOrdering::kAmd, CholeskyOrdering::kNatural}) {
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
  Cholesky cholesky(CholeskyOrdering::kNatural, false);
  cholesky.Factorize(a);
  EXPECT_GE(ExpectSolvesMatch(a, &cholesky, 6), 2);
}

TEST(SupernodalSolve, OneByOne) {
  Sparse a(1, 1);
  a.insert(0, 0) = 4.0;
  a.makeCompressed();
  Cholesky cholesky(CholeskyOrdering::kNatural, true);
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
  for (const CholeskyOrdering method : {CholeskyOrdering::kAmd, CholeskyOrdering::kNatural}) {
    Cholesky cholesky(method, true);
    cholesky.Factorize(a);
    ASSERT_EQ(cholesky.factor()->nsuper, 1u);
    EXPECT_EQ(ExpectSolvesMatch(a, &cholesky, 8), 1);
  }
}

TEST(SupernodalSolve, RefactorizationAfterConstructionIsHonored) {
  const Sparse a = Grid(20, 20, 9), other = Grid(20, 20, 10);  // the same pattern
  Cholesky cholesky(CholeskyOrdering::kMetis, true);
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
  Cholesky cholesky(CholeskyOrdering::kAmd, true);
  cholesky.Factorize(a);
  SupernodalSolver solver(cholesky.factor(), 2);
  const Eigen::VectorXd b = RandomVector(a.rows(), 13);
  Eigen::VectorXd x = b;
  solver.Solve(x.data(), x.data());
  EXPECT_EQ((x - SolveWith(&solver, b)).cwiseAbs().maxCoeff(), 0.0);
}

TEST(SupernodalSolve, RejectsASimplicialFactor) {
  const Sparse a = Grid(5, 5, 14);
  internal::CholmodContext context;
  context->supernodal = CHOLMOD_SIMPLICIAL;
  cholmod_sparse view = SymmetricView(a, StoredTriangle::kLower);
  cholmod_factor* factor = cholmod_analyze(&view, context.get());
  ASSERT_NE(factor, nullptr);
  ASSERT_TRUE(cholmod_factorize(&view, factor, context.get()));
  EXPECT_THROW(SupernodalSolver(factor, 2), Error);
  cholmod_free_factor(&factor, context.get());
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
  for (const CholeskyOrdering method : {CholeskyOrdering::kAmd, CholeskyOrdering::kMetis}) {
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

TEST(SupernodalCholesky, HalvesAndThreadsAgreeWithTheSolve) {
  const Sparse a = Grid(18, 16, 21);
  SupernodalCholesky cholesky({CholeskyOrdering::kMetis, true, false, 2});
  const cholmod_sparse view = SymmetricView(a, StoredTriangle::kLower);
  ASSERT_TRUE(cholesky.Analyze(view));
  ASSERT_TRUE(cholesky.Factorize(view));
  EXPECT_EQ(cholesky.size(), a.rows());
  EXPECT_GT(cholesky.flops(), 0.0);
  EXPECT_GE(cholesky.factor_nonzeros(), 0.5 * (a.nonZeros() + a.rows()));
  const Eigen::VectorXd b = RandomVector(a.rows(), 22);
  Eigen::VectorXd x(b.size());
  cholesky.Solve(b.data(), x.data());
  EXPECT_LE((a * x - b).norm(), 1e-12 * b.norm());
  Eigen::VectorXd halves = b;
  cholesky.Forward(halves.data());
  cholesky.Backward(halves.data());
  EXPECT_EQ((halves - x).cwiseAbs().maxCoeff(), 0.0);
  Eigen::VectorXd in_place = b;  // the solution over the right-hand side
  cholesky.Solve(in_place.data(), in_place.data());
  EXPECT_EQ((in_place - x).cwiseAbs().maxCoeff(), 0.0);
  Eigen::VectorXd threaded(b.size());
  cholesky.SolveOnThreads(b.data(), threaded.data());
  EXPECT_LE((threaded - x).norm(), 1e-13 * x.norm());
}

TEST(SupernodalCholesky, ColumnsAreSolvedTogetherAsEachAlone) {
  const Sparse a = Grid(18, 16, 31);
  SupernodalCholesky cholesky({CholeskyOrdering::kMetis});
  const cholmod_sparse view = SymmetricView(a, StoredTriangle::kLower);
  ASSERT_TRUE(cholesky.Analyze(view));
  ASSERT_TRUE(cholesky.Factorize(view));
  const int n = static_cast<int>(a.rows());
  for (int columns : {1, 3, 8}) {
    Eigen::MatrixXd b(n, columns);
    for (int c = 0; c < columns; ++c) b.col(c) = RandomVector(n, 40 + c);
    Eigen::MatrixXd x = b;
    cholesky.SolveColumns(x.data(), columns);
    for (int c = 0; c < columns; ++c) {
      Eigen::VectorXd alone(n);
      cholesky.Solve(b.col(c).data(), alone.data());
      EXPECT_LE((x.col(c) - alone).norm(), 1e-13 * alone.norm()) << "column " << c << " of " << columns;
      EXPECT_LE((a * x.col(c) - b.col(c)).norm(), 1e-12 * b.col(c).norm());
    }
  }
  // The single-column workspaces are kept apart: a solve after the columns is unchanged.
  const Eigen::VectorXd b = RandomVector(n, 50);
  Eigen::VectorXd first(n), again(n);
  cholesky.Solve(b.data(), first.data());
  Eigen::MatrixXd two(n, 2);
  two << b, b;
  cholesky.SolveColumns(two.data(), 2);
  cholesky.Solve(b.data(), again.data());
  EXPECT_EQ((first - again).cwiseAbs().maxCoeff(), 0.0);
}

TEST(SupernodalCholesky, ShiftsIndefiniteMatricesAndRefactorizations) {
  const Sparse a = Grid(12, 10, 23);
  const int n = static_cast<int>(a.rows());
  Sparse identity(n, n);
  identity.setIdentity();
  double max_diagonal = 0.0;
  for (int k = 0; k < n; ++k) max_diagonal = std::max(max_diagonal, a.coeff(k, k));
  const Sparse indefinite = Sparse(a - 2.0 * max_diagonal * identity);
  SupernodalCholesky cholesky;  // CHOLMOD's default ordering
  ASSERT_TRUE(cholesky.Analyze(SymmetricView(a, StoredTriangle::kLower)));
  EXPECT_FALSE(cholesky.Factorize(SymmetricView(indefinite, StoredTriangle::kLower)));
  // The same analysis, shifted back to positive definite: A - 2 d I + 3 d I.
  ASSERT_TRUE(cholesky.Factorize(SymmetricView(indefinite, StoredTriangle::kLower), 3.0 * max_diagonal));
  const Eigen::VectorXd b = RandomVector(n, 24);
  Eigen::VectorXd x(n);
  cholesky.Solve(b.data(), x.data());
  const Sparse shifted = Sparse(a + max_diagonal * identity);
  EXPECT_LE((shifted * x - b).norm(), 1e-12 * b.norm());
  ASSERT_TRUE(cholesky.Factorize(SymmetricView(a, StoredTriangle::kLower)));
  cholesky.Solve(b.data(), x.data());
  EXPECT_LE((a * x - b).norm(), 1e-12 * b.norm());
}

// Bitwise equality of two supernodal factors: permutation, supernodes, row indices and
// (if numeric) values.
void ExpectSameFactor(const cholmod_factor& f, const cholmod_factor& g) {
  ASSERT_EQ(f.n, g.n);
  ASSERT_EQ(f.is_super, g.is_super);
  ASSERT_EQ(f.xtype, g.xtype);
  ASSERT_TRUE(f.is_super);
  ASSERT_EQ(f.nsuper, g.nsuper);
  ASSERT_EQ(f.ssize, g.ssize);
  ASSERT_EQ(f.xsize, g.xsize);
  auto same = [](const void* a, const void* b, std::size_t count, std::size_t bytes) {
    return std::equal(static_cast<const char*>(a), static_cast<const char*>(a) + count * bytes,
                      static_cast<const char*>(b));
  };
  EXPECT_TRUE(same(f.Perm, g.Perm, f.n, sizeof(int)));
  EXPECT_TRUE(same(f.super, g.super, f.nsuper + 1, sizeof(int)));
  EXPECT_TRUE(same(f.pi, g.pi, f.nsuper + 1, sizeof(int)));
  EXPECT_TRUE(same(f.px, g.px, f.nsuper + 1, sizeof(int)));
  EXPECT_TRUE(same(f.s, g.s, f.ssize, sizeof(int)));
  if (f.xtype == CHOLMOD_REAL) EXPECT_TRUE(same(f.x, g.x, f.xsize, sizeof(double)));
}

// A copy of an analysis stands for an analysis of its own: for another matrix of the
// pattern, the factor and the solves are those of analysing that matrix, bit for bit,
// and the analysis copied from is still factorized as before.
TEST(SupernodalCholesky, CopiedAnalysisFactorizesAsItsOwn) {
  const Sparse a = Grid(18, 16, 61), b = Grid(18, 16, 62);
  ASSERT_TRUE(std::equal(a.outerIndexPtr(), a.outerIndexPtr() + a.outerSize() + 1, b.outerIndexPtr()));
  ASSERT_TRUE(std::equal(a.innerIndexPtr(), a.innerIndexPtr() + a.nonZeros(), b.innerIndexPtr()));
  ASSERT_NE((a - b).norm(), 0.0);
  const cholmod_sparse view_a = SymmetricView(a, StoredTriangle::kLower);
  const cholmod_sparse view_b = SymmetricView(b, StoredTriangle::kLower);
  const int n = static_cast<int>(a.rows());
  const Eigen::VectorXd rhs = RandomVector(n, 63);
  for (const CholeskyOrdering method : {CholeskyOrdering::kCholmodDefault, CholeskyOrdering::kMetis}) {
    SCOPED_TRACE(static_cast<int>(method));
    SupernodalCholesky analysed({method}), copied({method}), own({method});
    ASSERT_TRUE(analysed.Analyze(view_a));
    ASSERT_TRUE(copied.CopyAnalysis(analysed));
    ASSERT_TRUE(own.Analyze(view_b));
    ExpectSameFactor(*copied.factor(), *own.factor());
    EXPECT_EQ(copied.flops(), own.flops());
    EXPECT_EQ(copied.factor_nonzeros(), own.factor_nonzeros());
    ASSERT_TRUE(copied.Factorize(view_b));
    ASSERT_TRUE(own.Factorize(view_b));
    ExpectSameFactor(*copied.factor(), *own.factor());
    Eigen::VectorXd x(n), y(n);
    copied.Solve(rhs.data(), x.data());
    own.Solve(rhs.data(), y.data());
    EXPECT_EQ((x - y).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LE((b * x - rhs).norm(), 1e-12 * rhs.norm());
    // The source: its own matrix, unaffected by the copy.
    ASSERT_TRUE(analysed.Factorize(view_a));
    analysed.Solve(rhs.data(), x.data());
    EXPECT_LE((a * x - rhs).norm(), 1e-12 * rhs.norm());
    // A factorized analysis is not copied (its values would be).
    SupernodalCholesky late({method});
    EXPECT_THROW(late.CopyAnalysis(analysed), Error);
    EXPECT_FALSE(late.analyzed());
  }
}

// A diagonal block factorized from the whole upper triangle it sits in, without a copy
// of the block: the factor of the block's own copy, bit for bit, shifted too, and again
// after its values were freed.
TEST(SupernodalCholesky, BlockOfALargerMatrixFactorizesAsItsCopy) {
  const Sparse whole = Grid(18, 16, 71);
  const Sparse upper = whole.triangularView<Eigen::Upper>();
  const int begin = 3 * 50, size = 3 * 120;
  const Sparse block = upper.block(begin, begin, size, size);
  const cholmod_sparse view = SymmetricView(block, StoredTriangle::kUpper);
  const Eigen::VectorXd rhs = RandomVector(size, 72);
  for (const CholeskyOrdering method : {CholeskyOrdering::kCholmodDefault, CholeskyOrdering::kMetis}) {
    for (const double shift : {0.0, 0.5}) {
      SCOPED_TRACE(std::to_string(static_cast<int>(method)) + " shift " + std::to_string(shift));
      SupernodalCholesky from_copy({method}), from_whole({method});
      ASSERT_TRUE(from_copy.Analyze(view));
      ASSERT_TRUE(from_whole.Analyze(view));
      ASSERT_TRUE(from_copy.Factorize(view, shift));
      ASSERT_TRUE(from_whole.FactorizeBlock(upper, begin, size, shift));
      ExpectSameFactor(*from_whole.factor(), *from_copy.factor());
      // Only the upper triangle is read: the matrix with both triangles stored too.
      ASSERT_TRUE(from_whole.FactorizeBlock(whole, begin, size, shift));
      ExpectSameFactor(*from_whole.factor(), *from_copy.factor());
      // Freed values are allocated again by the next factorization, to the same factor.
      from_whole.ReleaseFactorValues();
      EXPECT_EQ(from_whole.factor()->xtype, CHOLMOD_PATTERN);
      ASSERT_TRUE(from_whole.FactorizeBlock(upper, begin, size, shift));
      ExpectSameFactor(*from_whole.factor(), *from_copy.factor());
      EXPECT_EQ(from_whole.factor()->ordering, from_copy.factor()->ordering);
      Eigen::VectorXd x(size), y(size);
      from_whole.Solve(rhs.data(), x.data());
      from_copy.Solve(rhs.data(), y.data());
      EXPECT_EQ((x - y).cwiseAbs().maxCoeff(), 0.0);
      const Sparse shifted = Sparse(Sparse(whole.block(begin, begin, size, size)) +
                                    shift * Sparse(Eigen::VectorXd::Ones(size).asDiagonal()));
      EXPECT_LE((shifted * x - rhs).norm(), 1e-12 * rhs.norm());
    }
  }
}

// The caller's own order: a fill-reducing order, postordered, applied to the matrix,
// then factorized as it stands (natural ordering, no postorder, huge pages advised).
TEST(SupernodalCholesky, MatrixInTheCallersPostorderedOrder) {
  const Sparse a = Grid(16, 14, 25);
  const int n = static_cast<int>(a.rows());
  internal::CholmodContext context;
  std::vector<int> order(n), post(n);
  for (const CholeskyOrdering ordering :
       {CholeskyOrdering::kAmd, CholeskyOrdering::kMetis, CholeskyOrdering::kNestedDissection}) {
    ASSERT_TRUE(internal::FillReducingOrder(SymmetricView(a, StoredTriangle::kUpper), ordering, &context, order.data()));
    std::vector<int> sorted = order;
    std::sort(sorted.begin(), sorted.end());
    for (int k = 0; k < n; ++k) ASSERT_EQ(sorted[k], k);
  }
  EXPECT_FALSE(internal::FillReducingOrder(SymmetricView(a, StoredTriangle::kUpper),
                                           CholeskyOrdering::kCholmodDefault, &context, order.data()));
  for (int k = 0; k < n; ++k) ASSERT_EQ(order[k], k);  // the identity when not ordered
  ASSERT_TRUE(internal::FillReducingOrder(SymmetricView(a, StoredTriangle::kUpper), CholeskyOrdering::kAmd,
                                          &context, order.data()));
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> to_order(n);  // row order[k] -> k
  for (int k = 0; k < n; ++k) to_order.indices()[order[k]] = k;
  const Sparse ordered = to_order * a * to_order.transpose();
  Sparse upper = ordered.triangularView<Eigen::Upper>();
  upper.makeCompressed();
  ASSERT_TRUE(internal::EliminationTreePostorder(SymmetricView(upper, StoredTriangle::kUpper), &context, post.data()));
  Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> to_post(n);
  for (int k = 0; k < n; ++k) to_post.indices()[order[post[k]]] = k;
  const Sparse permuted = to_post * a * to_post.transpose();
  SupernodalCholesky natural({CholeskyOrdering::kNatural, false, true, 1});
  const cholmod_sparse view = SymmetricView(permuted, StoredTriangle::kLower);
  ASSERT_TRUE(natural.Analyze(view));
  EXPECT_EQ(natural.factor()->ordering, CHOLMOD_NATURAL);
  ASSERT_TRUE(natural.Factorize(view));
  const Eigen::VectorXd b = RandomVector(n, 26);
  const Eigen::VectorXd pb = to_post * b;
  Eigen::VectorXd px(n);
  natural.Solve(pb.data(), px.data());
  const Eigen::VectorXd x = to_post.inverse() * px;
  EXPECT_LE((a * x - b).norm(), 1e-12 * b.norm());
  // A postordered matrix needs no further postorder: the same fill as CHOLMOD's own
  // AMD with postorder.
  SupernodalCholesky amd({CholeskyOrdering::kAmd, true});
  ASSERT_TRUE(amd.Analyze(SymmetricView(a, StoredTriangle::kLower)));
  EXPECT_EQ(natural.factor_nonzeros(), amd.factor_nonzeros());
}

}  // namespace
}  // namespace shellspace
