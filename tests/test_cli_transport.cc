// The Schild's ladder and eigenmode subcommands end to end: shipped examples, outputs,
// JSON summaries against the library, exit codes.
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "shellspace/eigenmodes.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/shape.h"
#include "test_util.h"

namespace shellspace {
namespace {

using testing::RunTool;
using testing::ToolRun;

nlohmann::json ReadJson(const std::string& path) {
  std::ifstream in(path);
  return nlohmann::json::parse(in);
}

TEST(CliTransport, TransportWritesTheTransportedShapeAndItsEnergy) {
  const std::string out = testing::TempDir() + "/t";
  const std::string hex = testing::DataPath("hexagon.obj"), bump = testing::DataPath("hexagon_bump.obj");
  // BASE = hexagon, TARGET = bump, VARIATION = the bump itself: carried along its own
  // geodesic.
  const ToolRun run = RunTool("transport " + hex + " " + bump + " " + bump +
                              " --rungs 1 --steps 2 --solver ceres --quiet --out " + out);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json summary = ReadJson(out + "/summary.json");
  EXPECT_TRUE(summary.at("converged").get<bool>());
  EXPECT_EQ(summary.at("rungs").size(), 1u);
  const Shape base = LoadShape(hex);
  const Positions target = LoadCompatiblePositions(bump, base.topology);
  const Positions transported = LoadCompatiblePositions(out + "/transported.obj", base.topology);
  EXPECT_NEAR(summary.at("transported_energy").at("total").get<double>(),
              ElasticEnergy(base.topology, target, transported, Material()).total, 1e-12);
  EXPECT_TRUE(std::filesystem::exists(out + "/base_00.obj") && std::filesystem::exists(out + "/base_01.obj"));
}

TEST(CliTransport, ExamplesRunWithoutArguments) {
  for (const std::string command : {"transport --rungs 2", "holonomy", "combine --method A"}) {
    const std::string out = testing::TempDir() + "/x";
    const ToolRun run = RunTool(command + " --json --out " + out);
    ASSERT_EQ(run.exit_code, 0) << command << ": " << run.err;
    EXPECT_NE(run.err.find("example"), std::string::npos) << command;
    const nlohmann::json printed = nlohmann::json::parse(run.out);
    EXPECT_EQ(printed, ReadJson(out + "/summary.json")) << command;
    EXPECT_TRUE(printed.at("converged").get<bool>()) << command;
  }
}

TEST(CliTransport, HolonomyReportsTheRelativeDistance) {
  const ToolRun run = RunTool("holonomy --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  const double distance = j.at("holonomy_l2").get<double>(), norm = j.at("variation_l2").get<double>();
  EXPECT_GT(distance, 0.0);
  EXPECT_LT(distance, 0.1 * norm);
  EXPECT_DOUBLE_EQ(j.at("relative_holonomy").get<double>(), distance / norm);
}

TEST(CliTransport, ModesMatchTheLibrary) {
  const std::string out = testing::TempDir() + "/m";
  const std::string shape = testing::DataPath("hexagon_bump.obj");
  const ToolRun run = RunTool("modes " + shape + " --modes 3 --shoot 0 --shoot-steps 3 --quiet --out " + out);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json j = ReadJson(out + "/summary.json");
  const Shape s = LoadShape(shape);
  EigenmodeOptions options;
  options.num_modes = 3;
  const Eigenmodes e = MetricEigenmodes(s.topology, s.positions, Material(), options);
  ASSERT_EQ(j.at("modes").size(), 3u);
  for (int i = 0; i < 3; ++i)
    EXPECT_NEAR(j.at("modes")[i].at("eigenvalue").get<double>(), e.values[i], 1e-9 * e.values[i]);
  EXPECT_EQ(j.at("shot").at("files").size(), 4u);
  EXPECT_TRUE(std::filesystem::exists(out + "/mode_02.obj"));
}

TEST(CliTransport, BadInputIsAOneLineError) {
  const std::string hex = testing::DataPath("hexagon.obj"), plate = testing::DataPath("plate.obj");
  const ToolRun odd = RunTool("transport " + hex + " " + hex + " " + hex + " --steps 3");
  EXPECT_EQ(odd.exit_code, 1);
  EXPECT_NE(odd.err.find("even"), std::string::npos) << odd.err;
  const ToolRun mismatch = RunTool("transport " + hex + " " + hex + " " + plate);
  EXPECT_EQ(mismatch.exit_code, 1);
  EXPECT_NE(mismatch.err.find("plate.obj"), std::string::npos) << mismatch.err;
  const ToolRun partial = RunTool("holonomy " + hex);
  EXPECT_EQ(partial.exit_code, 1);
  const ToolRun eps = RunTool("transport --epsilon 2");
  EXPECT_EQ(eps.exit_code, 1);
  EXPECT_NE(eps.err.find("epsilon"), std::string::npos) << eps.err;
}

}  // namespace
}  // namespace shellspace
