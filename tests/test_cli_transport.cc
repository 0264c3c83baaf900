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
#include "shellspace/procedural.h"
#include "shellspace/shape.h"
#include "shellspace/transport.h"
#include "shellspace/transport.h"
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
  // The automatic eps (the default): chosen, its estimate reported; a given one has none.
  EXPECT_TRUE(summary.at("epsilon_automatic").get<bool>());
  const double eps = summary.at("epsilon").get<double>();
  EXPECT_TRUE(eps > 0.0 && eps <= 1.0) << eps;
  EXPECT_GT(summary.at("epsilon_error_estimate").get<double>(), 0.0);
  EXPECT_GE(summary.at("epsilon_trial_rungs").get<int>(), 1);
  const ToolRun given = RunTool("transport " + hex + " " + bump + " " + bump +
                                " --rungs 1 --steps 2 --solver ceres --epsilon 1 --json");
  ASSERT_EQ(given.exit_code, 0) << given.err;
  const nlohmann::json given_summary = nlohmann::json::parse(given.out);
  EXPECT_FALSE(given_summary.at("epsilon_automatic").get<bool>());
  EXPECT_EQ(given_summary.at("epsilon").get<double>(), 1.0);
  EXPECT_TRUE(given_summary.at("epsilon_error_estimate").is_null());
  EXPECT_EQ(given_summary.at("epsilon_trial_rungs").get<int>(), 0);
}

TEST(CliTransport, ExamplesRunWithoutArguments) {
  for (const std::string command : {"transport --rungs 2", "holonomy", "combine --method A", "triangle --edge-steps 2"}) {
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

TEST(CliTransport, TriangleMatchesTheLibrary) {
  const std::string p = testing::DataPath("plate.obj"), bent = testing::DataPath("plate_bent.obj"),
                    rolled = testing::DataPath("plate_rolled.obj");
  const std::string out = testing::TempDir() + "/t";
  const ToolRun run = RunTool("triangle " + p + " " + bent + " " + rolled +
                              " --fraction 0.25 --edge-steps 2 --steps 2 --quiet --out " + out);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json j = ReadJson(out + "/summary.json");
  const Shape plate = LoadShape(p);
  const Positions v1 = Blend(plate.positions, LoadCompatiblePositions(bent, plate.topology), 0.25);
  const Positions v2 = Blend(plate.positions, LoadCompatiblePositions(rolled, plate.topology), 0.25);
  const TriangleResult t = GeodesicTriangle(plate.topology, {plate.positions, v1, v2}, 2, 2, Material());
  ASSERT_TRUE(t.converged) << t.message;
  EXPECT_TRUE(j.at("converged").get<bool>());
  EXPECT_NEAR(j.at("objective").get<double>(), t.objective, 1e-9 * t.objective);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(j.at("vertex_distances")[i].get<double>(), t.vertex_distances[i], 1e-6 * t.vertex_distances[i]);
    EXPECT_NEAR(j.at("edge_lengths")[i].get<double>(), t.edge_lengths[i], 1e-9 * t.edge_lengths[i]);
  }
  ASSERT_EQ(j.at("points").size(), 3u);  // one inner point per 2-step edge
  for (const nlohmann::json& point : j.at("points"))
    EXPECT_DOUBLE_EQ(point.at("excess").get<double>(), point.at("distance").get<double>() - point.at("flat").get<double>());
  const Positions barycenter = LoadCompatiblePositions(out + "/barycenter.obj", plate.topology);
  EXPECT_LT(testing::AlignedDistance(barycenter, t.barycenter), 1e-6);
  EXPECT_TRUE(std::filesystem::exists(out + "/edge2_02.obj") && std::filesystem::exists(out + "/spoke0_02.obj"));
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
