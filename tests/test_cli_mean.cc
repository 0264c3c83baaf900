// shellspace mean: the files and summary it writes, agreement with the library on the
// written shapes, its scene task, and one-line errors that write nothing.
#include <algorithm>
#include <filesystem>
#include <string>

#include <gtest/gtest.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/path_energy.h"
#include "shellspace/shape.h"
#include "cli_test_util.h"

namespace shellspace {
namespace {

using testing::DataPath;
using testing::RunTool;
using testing::RunToolJson;

const std::string kShapes = DataPath("plate_bent.obj") + " " + DataPath("plate_bump.obj") + " " +
                            DataPath("plate_rolled.obj");

TEST(CliMean, ElasticAverageWritesTheMeanAndItsObjective) {
  const std::string dir = testing::TempDir() + "/mean";
  const nlohmann::json summary = RunToolJson("mean " + kShapes + " --weights 1 2 1 --out " + dir);
  ASSERT_TRUE(summary.value("converged", false)) << summary.dump();
  EXPECT_EQ(summary["mean"], "elastic");
  for (const char* key : {"objective", "iterations", "el_residual", "seconds"}) EXPECT_TRUE(summary.contains(key)) << key;
  ASSERT_EQ(summary["inputs"].size(), 3u);
  EXPECT_DOUBLE_EQ(summary["inputs"][1]["weight"].get<double>(), 0.5);
  // The objective of the written mean, from the library.
  const Shape mean = LoadShape(dir + "/mean.obj");
  const Material material{1.0, 1.0, 1e-3};
  double objective = 0.0;
  const char* files[3] = {"plate_bent.obj", "plate_bump.obj", "plate_rolled.obj"};
  const double weights[3] = {0.25, 0.5, 0.25};
  for (int i = 0; i < 3; ++i) {
    const Positions s = LoadCompatiblePositions(DataPath(files[i]), mean.topology);
    objective += weights[i] * ElasticEnergy(mean.topology, s, mean.positions, material).total;
  }
  EXPECT_NEAR(summary["objective"].get<double>(), objective, 1e-10 * objective);
  const nlohmann::json written = nlohmann::json::parse(testing::ReadFile(dir + "/summary.json"));
  EXPECT_EQ(written["objective"], summary["objective"]);
}

TEST(CliMean, GeodesicMeanWritesEveryPath) {
  const std::string dir = testing::TempDir() + "/geodesic";
  const nlohmann::json summary = RunToolJson("mean " + DataPath("plate_bent.obj") + " " + DataPath("plate_bump.obj") +
                                             " --geodesic --steps 2 --out " + dir);
  ASSERT_TRUE(summary.value("converged", false)) << summary.dump();
  EXPECT_EQ(summary["mean"], "geodesic");
  EXPECT_EQ(summary["steps_K"], 2);
  EXPECT_GT(summary["elastic_average_iterations"].get<int>(), 0);
  const Shape mean = LoadShape(dir + "/mean.obj");
  double objective = 0.0;
  for (const char* path : {"/path_00", "/path_01"}) {
    Path shapes;
    for (int k = 0; k <= 2; ++k)
      shapes.push_back(LoadCompatiblePositions(dir + path + "/shape_0" + std::to_string(k) + ".obj", mean.topology));
    EXPECT_EQ((shapes.back() - mean.positions).cwiseAbs().maxCoeff(), 0.0);
    objective += 0.5 * EvaluatePathEnergy(mean.topology, shapes, Material{1.0, 1.0, 1e-3}).energy;
  }
  EXPECT_NEAR(summary["objective"].get<double>(), objective, 1e-10 * objective);
}

TEST(CliMean, ListOfTheShippedCollection) {
  // The shapes of --list follow the positional ones: the flat plate twice weighs it double.
  const std::string list = DataPath("collection/shapes.txt");
  const nlohmann::json listed = RunToolJson("mean --list " + list + " --geodesic --steps 2");
  ASSERT_TRUE(listed.value("converged", false)) << listed.dump();
  ASSERT_EQ(listed["inputs"].size(), 10u);
  const nlohmann::json both = RunToolJson("mean " + DataPath("collection/flat.obj") + " --list " + list);
  ASSERT_EQ(both["inputs"].size(), 11u);
  EXPECT_DOUBLE_EQ(both["inputs"][0]["weight"].get<double>(), 1.0 / 11);
  EXPECT_EQ(both["inputs"][0]["file"], both["inputs"][1]["file"]);
}

TEST(CliMean, SceneTaskReproducesTheRun) {
  const std::string dir = testing::TempDir();
  const nlohmann::json direct =
      RunToolJson("mean " + kShapes + " --save-scene " + dir + "/scene.json --out " + dir + "/direct");
  const nlohmann::json scene = RunToolJson("run " + dir + "/scene.json --out " + dir + "/scene");
  EXPECT_EQ(direct["objective"], scene["objective"]);
  EXPECT_TRUE(std::filesystem::exists(dir + "/scene/mean.obj"));
}

TEST(CliMean, BadInputIsOneLineAndWritesNothing) {
  const std::string dir = testing::TempDir() + "/bad";
  for (const std::string& args : {"mean " + kShapes + " --weights 1 2 --out " + dir,
                                  "mean " + kShapes + " --weights 1 -1 1 --out " + dir,
                                  "mean " + DataPath("plate_bent.obj") + " " + DataPath("hexagon.obj") + " --out " + dir,
                                  "mean " + kShapes + " --geodesic --steps 0 --out " + dir}) {
    const testing::ToolRun run = RunTool(args);
    EXPECT_EQ(run.exit_code, 1) << args;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_FALSE(std::filesystem::exists(dir)) << args;
  }
}

}  // namespace
}  // namespace shellspace
