// The geodesic mean and the elastic average under mpirun (mean.h, MeanOptions::processes):
// 1, 2 and 3 ranks write the same files, byte for byte, as one process without MPI
// with the same thread count, and the same summary but for its timings and folder.
// Skipped where the tool is built without MPI (SHELLSPACE_MPIEXEC undefined).
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "test_util.h"

namespace shellspace {
namespace {

// The first four shapes of the plate collection (289 vertices).
std::string Shapes() {
  std::string shapes;
  for (const char* name : {"flat.obj", "bent_x.obj", "twisted.obj", "bent_y.obj"})
    shapes += " " + testing::DataPath("collection/" + std::string(name));
  return shapes;
}

#ifdef SHELLSPACE_MPIEXEC
testing::ToolRun RunUnderMpi(int ranks, const std::string& args) {
  // As root (CI containers) Open MPI refuses to start without --allow-run-as-root;
  // --oversubscribe lets 3 ranks run on fewer cores.
  return testing::RunProgram(SHELLSPACE_MPIEXEC, "--allow-run-as-root --oversubscribe -np " + std::to_string(ranks) +
                                                     " " + SHELLSPACE_TOOL + " " + args);
}
#endif

// The summary without what differs between runs of one computation: its timings, its
// memory and the folder its files are in.
nlohmann::json Comparable(nlohmann::json summary) {
  for (const char* key : {"seconds", "peak_memory_mb", "files"}) summary.erase(key);
  return summary;
}

// Every file of folder a equals b's of the same name, and b has no others.
void ExpectSameFolder(const std::string& a, const std::string& b) {
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(a))
    if (entry.is_regular_file()) names.push_back(std::filesystem::relative(entry.path(), a).string());
  std::size_t count = 0;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(b)) count += entry.is_regular_file();
  ASSERT_GT(names.size(), 1u);
  EXPECT_EQ(names.size(), count);
  for (const std::string& name : names) {
    if (name == "summary.json") {
      EXPECT_EQ(Comparable(nlohmann::json::parse(testing::ReadFile(a + "/" + name))),
                Comparable(nlohmann::json::parse(testing::ReadFile(b + "/" + name))));
    } else {
      EXPECT_TRUE(testing::ReadFile(a + "/" + name) == testing::ReadFile(b + "/" + name)) << name << " differs";
    }
  }
}

// One mean run as one process, then under mpirun with 1, 2 and 3 ranks.
void ExpectSameUnderMpi(const std::string& args) {
#ifndef SHELLSPACE_MPIEXEC
  GTEST_SKIP() << "the tool is built without MPI (SHELLSPACE_MPI=OFF or no libopenmpi-dev)";
#else
  const std::string dir = testing::TempDir();
  const testing::ToolRun serial = testing::RunTool(args + " --quiet --out " + dir + "/serial");
  ASSERT_EQ(serial.exit_code, 0) << serial.err;
  for (int ranks : {1, 2, 3}) {
    const std::string out = dir + "/ranks" + std::to_string(ranks);
    const testing::ToolRun run = RunUnderMpi(ranks, args + " --quiet --out " + out);
    ASSERT_EQ(run.exit_code, 0) << ranks << " ranks: " << run.err;
    // Rank 0 alone prints the result.
    const std::string line = " of 4 shapes: ";
    EXPECT_NE(run.out.find(line), std::string::npos) << run.out;
    EXPECT_EQ(run.out.find(line), run.out.rfind(line)) << run.out;
    SCOPED_TRACE(std::to_string(ranks) + " ranks");
    ExpectSameFolder(dir + "/serial", out);
  }
#endif
}

TEST(CliMpiMean, GeodesicMeanEqualsOneProcess) {
  // K = 4: coarse to fine (the K = 2 mean, midpoints, the K = 4 joint solve).
  ExpectSameUnderMpi("mean" + Shapes() + " --geodesic --steps 4 --threads 1");
}

TEST(CliMpiMean, GeodesicMeanWithThreadsAndFixedBoundaryEqualsOneProcess) {
  ExpectSameUnderMpi("mean" + Shapes() + " --weights 1 2 0 1 --geodesic --steps 3 --threads 2 --fixed-boundary");
}

TEST(CliMpiMean, ElasticAverageEqualsOneProcess) { ExpectSameUnderMpi("mean" + Shapes() + " --threads 1"); }

TEST(CliMpiMean, SceneRunEqualsOneProcess) {
#ifndef SHELLSPACE_MPIEXEC
  GTEST_SKIP() << "the tool is built without MPI (SHELLSPACE_MPI=OFF or no libopenmpi-dev)";
#else
  const std::string dir = testing::TempDir();
  const testing::ToolRun saved = testing::RunTool("mean" + Shapes() + " --geodesic --steps 2 --threads 1 --quiet --out " +
                                                  dir + "/serial --save-scene " + dir + "/mean.json");
  ASSERT_EQ(saved.exit_code, 0) << saved.err;
  const testing::ToolRun run = RunUnderMpi(2, "run " + dir + "/mean.json --quiet --out " + dir + "/scene");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  ExpectSameFolder(dir + "/serial", dir + "/scene");
#endif
}

}  // namespace
}  // namespace shellspace
