// The guards that keep CHOLMOD's OpenMP and OpenBLAS's threads out of the solvers'
// way (src/linalg/serial_threads.h): what they set, that they restore it, and that CHOLMOD's
// factors do not change under them.
#include "linalg/serial_threads.h"

#include <dlfcn.h>
#include <gtest/gtest.h>
#include <omp.h>

#include <Eigen/CholmodSupport>
#include <Eigen/Sparse>
#include <thread>

#include "shellspace/extrapolation.h"
#include "shellspace/metric.h"
#include "shellspace/procedural.h"
#include "shellspace/topology.h"

namespace shellspace {
namespace {

using internal::SerialBlas;
using internal::SerialOpenMp;

TEST(SerialOpenMp, SerializesTheCallingThreadAndRestores) {
  const int before = omp_get_max_active_levels();
  ASSERT_GT(before, 0);
  {
    SerialOpenMp outer;
    EXPECT_EQ(omp_get_max_active_levels(), 0);
    {
      SerialOpenMp inner;
      EXPECT_EQ(omp_get_max_active_levels(), 0);
    }
    EXPECT_EQ(omp_get_max_active_levels(), 0);
    int other_thread = -1;
    std::thread([&] { other_thread = omp_get_max_active_levels(); }).join();
    EXPECT_EQ(other_thread, before);  // another thread keeps its own setting
  }
  EXPECT_EQ(omp_get_max_active_levels(), before);
}

TEST(SerialOpenMp, CholmodFactorsAreBitwiseUnchanged) {
  // Large enough (11 k unknowns) for CHOLMOD's supernodes to open its OpenMP regions.
  const TriangleMesh plate = MakePlate(60, 60);
  const Topology topology = Topology::FromFaces(plate.faces, plate.vertices.rows());
  const Positions bent = BendPlate(plate.vertices, 0.7, 0.3);
  // The metric, made definite (it vanishes on rigid motions) by a small shift.
  Eigen::SparseMatrix<double> a = RestHessian(topology, bent, Material{1, 1, 1e-2});
  for (int i = 0; i < a.rows(); ++i) a.coeffRef(i, i) += 1e-3;
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(a.rows(), -1.0, 2.0);
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> shipped(a);
  ASSERT_EQ(shipped.info(), Eigen::Success);
  const Eigen::VectorXd x_shipped = shipped.solve(b);
  Eigen::VectorXd x_serial;
  {
    SerialOpenMp serial;
    Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> factor(a);
    ASSERT_EQ(factor.info(), Eigen::Success);
    x_serial = factor.solve(b);
  }
  EXPECT_EQ((x_serial - x_shipped).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_LT((a * x_serial - b).norm(), 1e-9 * b.norm());
}

struct OpenBlasThreads {
  int (*get)() = reinterpret_cast<int (*)()>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  void (*set)(int) = reinterpret_cast<void (*)(int)>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
};

TEST(SerialBlas, HoldsOpenBlasAtOneThreadWhileAnyGuardLives) {
  OpenBlasThreads blas;
  if (blas.get == nullptr || blas.set == nullptr) GTEST_SKIP() << "the BLAS in this process is not OpenBLAS";
  const int original = blas.get();
  blas.set(2);
  if (blas.get() != 2) {
    blas.set(original);
    GTEST_SKIP() << "OpenBLAS was built for a single thread";
  }
  {
    SerialBlas single_threaded_solver(1);  // leaves the cores to BLAS
    EXPECT_EQ(blas.get(), 2);
  }
  {
    SerialBlas outer(2);
    EXPECT_EQ(blas.get(), 1);
    {
      SerialBlas nested(2);
      EXPECT_EQ(blas.get(), 1);
    }
    EXPECT_EQ(blas.get(), 1);
  }
  EXPECT_EQ(blas.get(), 2);
  // Guards on two threads whose lifetimes overlap: the count is restored by the last.
  auto first = std::make_unique<SerialBlas>(2);
  int inside_second = 0, after_first_left = 0;
  std::thread second([&] {
    SerialBlas guard(2);
    inside_second = blas.get();
    first.reset();
    after_first_left = blas.get();
  });
  second.join();
  EXPECT_EQ(inside_second, 1);
  EXPECT_EQ(after_first_left, 1);
  EXPECT_EQ(blas.get(), 2);
  blas.set(original);
}

}  // namespace
}  // namespace shellspace
