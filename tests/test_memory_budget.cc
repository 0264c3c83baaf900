// The memory check after a factorization's symbolic analysis (src/linalg/
// memory_budget.h): a problem whose factor exceeds the budget stops with an Error that
// names the estimate and the budget, before any numeric factorization, in the Newton
// solver of interpolation (CHOLMOD) and in extrapolation's Newton-LU (UMFPACK); within
// the budget nothing changes.
#include "linalg/memory_budget.h"

#include <string>

#include <gtest/gtest.h>

#include "shellspace/extrapolation.h"
#include "shellspace/interpolation.h"
#include "shellspace/mesh_io.h"
#include "shellspace/shape.h"
#include "test_util.h"

namespace shellspace {
namespace {

// Restores the system's figure however the test ends.
struct BudgetLimit {
  explicit BudgetLimit(double bytes) { internal::SetMemoryBudgetLimit(bytes); }
  ~BudgetLimit() { internal::SetMemoryBudgetLimit(0.0); }
};

std::string ErrorOf(const std::function<void()>& run) {
  try {
    run();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(MemoryBudget, SystemFigureIsPositiveAndALimitReplacesIt) {
  EXPECT_GT(internal::MemoryBudgetBytes(), 0.0);
  {
    BudgetLimit limit(1234.0);
    EXPECT_EQ(internal::MemoryBudgetBytes(), 1234.0);
  }
  EXPECT_NE(internal::MemoryBudgetBytes(), 1234.0);
  EXPECT_NO_THROW(internal::CheckFitsInMemory(1e3, "a test"));
  const std::string message = ErrorOf([] { internal::CheckFitsInMemory(1e30, "a test allocation"); });
  EXPECT_EQ(message.rfind("a test allocation needs an estimated 1e+21 GB, more than the ", 0), 0u) << message;
}

TEST(MemoryBudget, InterpolationStopsBeforeFactorizing) {
  const Shape a = LoadShape(testing::DataPath("plate.obj"));
  const Positions b = LoadCompatiblePositions(testing::DataPath("plate_bent.obj"), a.topology);
  const Material material{1.0, 1.0, 1e-2};
  InterpolationOptions options;
  options.num_threads = 1;
  for (const NewtonLinearSolver solver : {NewtonLinearSolver::kBlockPcg, NewtonLinearSolver::kCholesky}) {
    options.linear_solver = solver;
    {
      BudgetLimit limit(1e4);  // far below any factor of the plate
      const std::string message = ErrorOf([&] { Interpolate(a.topology, a.positions, b, 4, material, options); });
      EXPECT_NE(message.find("a sparse Cholesky factor of "), std::string::npos) << message;
      EXPECT_NE(message.find("needs an estimated "), std::string::npos) << message;
      EXPECT_NE(message.find("more than the 1e-05 GB of memory available"), std::string::npos) << message;
    }
    InterpolationReport report;
    Interpolate(a.topology, a.positions, b, 4, material, options, &report);
    EXPECT_TRUE(report.converged) << report.message;
  }
}

TEST(MemoryBudget, NewtonLuStopsBeforeFactorizing) {
  const Shape a = LoadShape(testing::DataPath("hexagon.obj"));
  const Positions bump = LoadCompatiblePositions(testing::DataPath("hexagon_bump.obj"), a.topology);
  const Positions s1 = a.positions + 0.25 * (bump - a.positions);
  const Material material{1.0, 1.0, 0.1};
  ExtrapolationOptions options;
  options.num_threads = 1;
  options.solver = ExtrapolationSolver::kNewtonLU;
  {
    BudgetLimit limit(1e3);
    const std::string message = ErrorOf([&] { ExtrapolateStep(a.topology, a.positions, s1, material, options); });
    EXPECT_NE(message.find("a sparse LU factorization of "), std::string::npos) << message;
    EXPECT_NE(message.find("more than the 1e-06 GB of memory available"), std::string::npos) << message;
  }
  ExtrapolationReport report;
  ExtrapolateStep(a.topology, a.positions, s1, material, options, &report);
  EXPECT_TRUE(report.converged) << report.message;
}

}  // namespace
}  // namespace shellspace
