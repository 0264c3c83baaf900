// Helpers of the command-line tests (tests built with SHELLSPACE_TOOL defined and
// linked with nlohmann_json).
#ifndef SHELLSPACE_TESTS_CLI_TEST_UTIL_H_
#define SHELLSPACE_TESTS_CLI_TEST_UTIL_H_

#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace shellspace {
namespace testing {

// Runs `shellspace args --json`, expects exit code 0 and returns the printed object
// ({} on failure).
inline nlohmann::json RunToolJson(const std::string& args) {
  const ToolRun run = RunTool(args + " --json");
  EXPECT_EQ(run.exit_code, 0) << args << ": " << run.err;
  return run.exit_code == 0 ? nlohmann::json::parse(run.out) : nlohmann::json::object();
}

}  // namespace testing
}  // namespace shellspace

#endif  // SHELLSPACE_TESTS_CLI_TEST_UTIL_H_
