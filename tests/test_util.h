// Helpers shared by the tests.
#ifndef SHELLSPACE_TESTS_TEST_UTIL_H_
#define SHELLSPACE_TESTS_TEST_UTIL_H_

#include <functional>
#include <random>
#include <string>

#include "shellspace/types.h"

namespace shellspace {
namespace testing {

// Path of a shipped mesh under data/.
std::string DataPath(const std::string& name);
// Path of a third-party mesh under ../shared/data/, or "" if it is absent (tests
// then GTEST_SKIP with a message saying so).
std::string SharedDataPath(const std::string& name);

// positions + amplitude * uniform noise in [-1, 1]^3 per coordinate.
Positions Perturb(const Positions& positions, double amplitude, std::mt19937* rng);

// A random proper rigid motion (rotation and translation) applied to positions.
Positions RandomRigidMotion(const Positions& positions, std::mt19937* rng);

// Max vertex distance between a and b after the best rigid alignment of b onto a
// (Kabsch): zero iff the shapes are congruent.
double AlignedDistance(const Positions& a, const Positions& b);

// A fresh empty temporary directory (removed by the OS, not by the test).
std::string TempDir();

// The message of the shellspace::Error `run` throws, or "(no error)".
std::string ErrorOf(const std::function<void()>& run);

// The contents of a file ("" if it cannot be read).
std::string ReadFile(const std::string& path);

// What a run of a program printed and how it exited.
struct ToolRun {
  int exit_code;
  std::string out, err;
};

// Runs `program` with `args` (a shell-quoted string), capturing stdout and stderr.
ToolRun RunProgram(const std::string& program, const std::string& args);

#ifdef SHELLSPACE_TOOL
// Runs the shellspace tool (tests built with SHELLSPACE_TOOL defined).
inline ToolRun RunTool(const std::string& args) { return RunProgram(SHELLSPACE_TOOL, args); }
#endif

}  // namespace testing
}  // namespace shellspace

#endif  // SHELLSPACE_TESTS_TEST_UTIL_H_
