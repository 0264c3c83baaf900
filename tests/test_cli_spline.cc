// shellspace spline: the files and summary it writes, agreement with the library on the
// written shapes, its scene task, render's acceleration, the accuracy preset, render's
// wrap-around step of a periodic spline, and one-line errors.
#include <string>

#include <gtest/gtest.h>

#include "shellspace/path_energy.h"
#include "shellspace/shape.h"
#include "shellspace/spline.h"
#include "cli_test_util.h"

namespace shellspace {
namespace {

using testing::DataPath;
using testing::RunTool;
using testing::RunToolJson;

const std::string kKeys = DataPath("spline/key_0_flat.obj") + " " + DataPath("spline/key_1_bent_up.obj") + " " +
                          DataPath("spline/key_2_bent_down.obj");

TEST(CliSpline, WritesTheShapesAndTheSummary) {
  const std::string dir = testing::TempDir() + "/spline";
  const nlohmann::json summary = RunToolJson("spline " + kKeys + " --times 0 2 3 --bending-weight 0.001 --out " + dir);
  ASSERT_TRUE(summary.value("converged", false)) << summary.dump();
  EXPECT_EQ(summary["spline"], "open");
  EXPECT_EQ(summary["steps_K"], 3);
  for (const char* key : {"spline_energy", "piecewise_spline_energy", "iterations", "residual", "seconds"})
    EXPECT_TRUE(summary.contains(key)) << key;
  EXPECT_LT(summary["spline_energy"].get<double>(), summary["piecewise_spline_energy"].get<double>());
  ASSERT_EQ(summary["dissipation"].size(), 3u);
  ASSERT_EQ(summary["acceleration"].size(), 4u);
  // The written shapes: the key frames unchanged, F and the dissipation as summarized.
  const Shape first = LoadShape(dir + "/shape_00.obj");
  Path path = {first.positions};
  for (int k = 1; k <= 3; ++k)
    path.push_back(LoadCompatiblePositions(dir + "/shape_0" + std::to_string(k) + ".obj", first.topology));
  EXPECT_TRUE(path[2] == LoadCompatiblePositions(DataPath("spline/key_1_bent_up.obj"), first.topology));
  const Material material{1.0, 1.0, 1e-3};
  const double f = SplineEnergy(first.topology, path, {0, 2, 3}, material, SplineOptions(), 1e-13);
  EXPECT_NEAR(f, summary["spline_energy"].get<double>(), 1e-6 * f);
  const PathEnergySummary energy = EvaluatePathEnergy(first.topology, path, material);
  EXPECT_NEAR(summary["dissipation"][0].get<double>(), 9 * energy.steps[0].total, 1e-12 * energy.energy);
  // render: the acceleration next to the dissipation.
  const testing::ToolRun render = RunTool("render " + dir + " --data-only");
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const nlohmann::json data = nlohmann::json::parse(testing::ReadFile(dir + "/dissipation.json"));
  EXPECT_EQ(data["kind"], "spline");
  EXPECT_EQ(data["acceleration"], summary["acceleration"]);
}

TEST(CliSpline, SceneTaskRunsTheSameSpline) {
  const std::string dir = testing::TempDir();
  const nlohmann::json direct = RunToolJson("spline " + kKeys + " -M 1 --periodic --bending-weight 0.001 "
                                            "--save-scene " + dir + "/scene.json");
  const nlohmann::json scene = RunToolJson("run " + dir + "/scene.json");
  ASSERT_TRUE(scene.value("converged", false)) << scene.dump();
  EXPECT_EQ(scene["spline"], "periodic");
  EXPECT_EQ(scene["spline_energy"], direct["spline_energy"]);
  const testing::ToolRun check = RunTool("run --check " + DataPath("scenes/spline_plate.json"));
  EXPECT_EQ(check.exit_code, 0) << check.err;
}

TEST(CliSpline, AccuracyPresetAndPeriodicRenderWrapsAround) {
  const std::string dir = testing::TempDir() + "/spline_periodic";
  const nlohmann::json summary =
      RunToolJson("spline " + kKeys + " -M 2 --periodic --accuracy preview --bending-weight 0.001 --out " + dir);
  ASSERT_TRUE(summary.value("converged", false)) << summary.dump();
  EXPECT_EQ(summary["accuracy"], "preview");
  EXPECT_EQ(summary["tolerance"].get<double>(), 1e-2 * summary["initial_residual"].get<double>());
  ASSERT_EQ(summary["dissipation"].size(), 6u);
  // render draws the K steps of the loop: the last one returns from shape 5 to shape 0.
  const testing::ToolRun render = RunTool("render " + dir + " --data-only");
  ASSERT_EQ(render.exit_code, 0) << render.err;
  const nlohmann::json data = nlohmann::json::parse(testing::ReadFile(dir + "/dissipation.json"));
  ASSERT_EQ(data["steps"].size(), 6u);
  ASSERT_EQ(data["shapes"].size(), 7u);
  EXPECT_EQ(data["shapes"][6], data["shapes"][0]);
  for (int k = 0; k < 6; ++k)
    EXPECT_NEAR(data["steps"][k]["total"].get<double>(), summary["dissipation"][k].get<double>(),
                1e-12 * summary["dissipation"][k].get<double>())
        << "step " << k + 1;
}

TEST(CliSpline, BadInputGivesOneLineErrors) {
  const std::string two = DataPath("spline/key_0_flat.obj") + " " + DataPath("spline/key_1_bent_up.obj");
  for (const auto& [args, expected] : std::vector<std::pair<std::string, std::string>>{
           {"spline " + two, "at least 3 key frames"},
           {"spline " + DataPath("spline/key_0_flat.obj") + " --periodic", "at least 2 key frames"},
           {"spline " + kKeys + " --times 0 3 2", "must increase"},
           {"spline " + kKeys + " --times 0 2", "2 times for 3 key frames"}}) {
    const testing::ToolRun run = RunTool(args);
    EXPECT_NE(run.exit_code, 0) << args;
    EXPECT_NE(run.err.find(expected), std::string::npos) << args << ": " << run.err;
    EXPECT_EQ(run.err.find('\n'), run.err.size() - 1) << args << ": " << run.err;
  }
}

}  // namespace
}  // namespace shellspace
