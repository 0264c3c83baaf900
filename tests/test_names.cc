// The name tables of the option enums and of Termination (shellspace/names.h).
#include "shellspace/names.h"

#include <set>
#include <string>

#include <gtest/gtest.h>

namespace shellspace {
namespace {

// Every value of `Enum` (0 .. count - 1 as declared) has exactly one entry, its name
// is unique, and NameOf and ParseName invert each other.
template <typename Enum>
void ExpectCompleteTable(int count) {
  const auto& table = NameTable<Enum>();
  ASSERT_EQ(static_cast<int>(table.size()), count);
  std::set<std::string> names;
  std::set<int> values;
  for (const NamedValue<Enum>& entry : table) {
    EXPECT_TRUE(names.insert(entry.name).second) << entry.name;
    EXPECT_TRUE(values.insert(static_cast<int>(entry.value)).second) << entry.name;
    EXPECT_EQ(ParseName<Enum>(entry.name, "test"), entry.value);
    EXPECT_EQ(NameOf(entry.value), entry.name);
  }
  // The values are exactly 0 .. count - 1: no declared value lacks a name.
  EXPECT_EQ(*values.begin(), 0);
  EXPECT_EQ(*values.rbegin(), count - 1);
  EXPECT_EQ(Names<Enum>().size(), table.size());
  EXPECT_THROW(ParseName<Enum>("no such name", "test"), Error);
}

TEST(Names, EveryTableIsComplete) {
  ExpectCompleteTable<InterpolationSolver>(2);
  ExpectCompleteTable<HessianSource>(2);
  ExpectCompleteTable<NewtonLinearSolver>(2);
  ExpectCompleteTable<FillOrdering>(4);
  ExpectCompleteTable<CeresStrategy>(2);
  ExpectCompleteTable<CeresLinearSolver>(3);
  ExpectCompleteTable<InitialPath>(4);
  ExpectCompleteTable<ExtrapolationSolver>(3);
  ExpectCompleteTable<FixedMotion>(2);
  ExpectCompleteTable<CombineMethod>(3);
  ExpectCompleteTable<Accuracy>(3);
  ExpectCompleteTable<Termination>(11);
}

TEST(Names, TheSpellingsOfTheCommandLine) {
  EXPECT_EQ(NameOf(ExtrapolationSolver::kQuasiNewton), "quasi-newton");
  EXPECT_EQ(NameOf(FillOrdering::kNestedDissection), "nesdis");
  EXPECT_EQ(NameOf(Termination::kRoundingFloor), "rounding_floor");
  EXPECT_EQ(ParseName<NewtonLinearSolver>("pcg", "test"), NewtonLinearSolver::kBlockPcg);
  try {
    ParseName<Accuracy>("fast", "accuracy");
    FAIL() << "no error";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "accuracy: expected preview, default or reference, got 'fast'");
  }
}

}  // namespace
}  // namespace shellspace
