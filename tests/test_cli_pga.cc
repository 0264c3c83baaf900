// `shellspace pga` and `shellspace project` end to end on a small plate collection:
// the files they write, the summary's numbers against each other, the saved model
// feeding `project`, scenes, and bad input that exits 1 with one line and writes nothing.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "shellspace/mesh_io.h"
#include "shellspace/procedural.h"
#include "test_util.h"

namespace shellspace {
namespace {

using testing::RunTool;
using testing::RunToolJson;
using testing::ToolRun;

namespace fs = std::filesystem;

// Three bent plates of 49 vertices, a base point, and a plate of another connectivity in
// a fresh folder. (A bending weight of 1e-2: the default 1e-3 makes these short
// geodesics so soft that Newton from the linear blend stalls at the rounding level of E.)
struct CliPgaTest : public ::testing::Test {
  void SetUp() override {
    dir = testing::TempDir();
    const TriangleMesh plate = MakePlate(6, 6);
    WriteMesh(dir + "/a.obj", BendPlate(plate.vertices, 0.4), plate.faces);
    WriteMesh(dir + "/b.obj", BendPlate(plate.vertices, -0.2, 0.3), plate.faces);
    WriteMesh(dir + "/c.obj", AddBump(plate.vertices, 0.06, 0.3), plate.faces);
    WriteMesh(dir + "/base.obj", BendPlate(plate.vertices, 0.1), plate.faces);
    const TriangleMesh other = MakePlate(5, 5);
    WriteMesh(dir + "/other.obj", other.vertices, other.faces);
    shapes = dir + "/a.obj " + dir + "/b.obj " + dir + "/c.obj --bending-weight 0.01";
  }
  std::string dir, shapes;
};

TEST_F(CliPgaTest, PgaWritesTheModelThatProjectReads) {
  const nlohmann::json pga = RunToolJson("pga " + shapes + " --steps 2 --out " + dir + "/pga");
  ASSERT_TRUE(pga.value("converged", false)) << pga.dump();
  EXPECT_EQ(pga.at("base"), "geodesic mean");
  EXPECT_EQ(pga.at("rank"), 2);  // n - 1 at the mean
  const std::vector<double> variances = pga.at("variances"), explained = pga.at("explained_fractions");
  ASSERT_EQ(variances.size(), 3u);
  double total = 0.0;
  for (double v : variances) total += v;
  for (int j = 0; j < 3; ++j) EXPECT_NEAR(explained[j], variances[j] / total, 1e-15);
  EXPECT_NEAR(pga.at("cumulative_explained")[2].get<double>(), 1.0, 1e-14);
  EXPECT_GT(pga.at("mean").at("objective").get<double>(), 0.0);
  EXPECT_TRUE(pga.at("mean").at("converged").get<bool>());
  ASSERT_EQ(pga.at("logarithms").size(), 3u);
  for (const nlohmann::json& log : pga.at("logarithms")) EXPECT_TRUE(log.at("converged").get<bool>());
  for (const char* file : {"mean.obj", "summary.json", "model/model.json", "model/mean.ply", "model/modes.bin",
                           "mode_01_00.obj", "mode_01_03.obj", "mode_02_03.obj"})
    EXPECT_TRUE(fs::exists(dir + "/pga/" + file)) << file;
  EXPECT_FALSE(fs::exists(dir + "/pga/mode_03_00.obj"));

  // At the mean, the n - 1 modes leave the discretization residual of the n-th
  // direction (pga.h); one mode less leaves far more.
  const nlohmann::json all = RunToolJson("project " + dir + "/b.obj --model " + dir + "/pga/model --out " + dir + "/p");
  ASSERT_TRUE(all.value("converged", false)) << all.dump();
  EXPECT_EQ(all.at("coefficients").size(), 2u);
  EXPECT_TRUE(fs::exists(dir + "/p/reconstruction.obj"));
  EXPECT_TRUE(fs::exists(dir + "/p/summary.json"));
  const nlohmann::json one = RunToolJson("project " + dir + "/b.obj --model " + dir + "/pga/model --modes 1");
  EXPECT_GT(one.at("error").get<double>(), 10 * all.at("error").get<double>());
  // The coefficient of mode 1 does not depend on how many modes follow.
  EXPECT_DOUBLE_EQ(one.at("coefficients")[0].get<double>(), all.at("coefficients")[0].get<double>());
}

TEST_F(CliPgaTest, AtAGivenBasePointEveryModeReconstructsTheTrainingShapes) {
  const nlohmann::json pga =
      RunToolJson("pga " + shapes + " --steps 2 --base " + dir + "/base.obj --out " + dir + "/b");
  ASSERT_TRUE(pga.value("converged", false)) << pga.dump();
  EXPECT_EQ(pga.at("rank"), 3);  // n logarithms at a point other than their mean
  for (const char* shape : {"a", "b", "c"}) {
    const nlohmann::json all =
        RunToolJson("project " + dir + "/" + shape + ".obj --model " + dir + "/b/model --modes 3");
    ASSERT_TRUE(all.value("converged", false)) << all.dump();
    EXPECT_LT(all.at("error").get<double>(), 1e-14) << shape;
    EXPECT_LT(all.at("aligned_rms_distance").get<double>(), 1e-7) << shape;
  }
}

TEST_F(CliPgaTest, AListFileGivesTheSameCollection) {
  std::ofstream(dir + "/shapes.txt") << "# the collection\na.obj\n\nb.obj\n";
  const nlohmann::json listed = RunToolJson("pga " + dir + "/c.obj --list " + dir + "/shapes.txt --steps 1 --base " +
                                            dir + "/base.obj --bending-weight 0.01");
  const nlohmann::json given = RunToolJson("pga " + dir + "/c.obj " + dir + "/a.obj " + dir +
                                           "/b.obj --steps 1 --base " + dir + "/base.obj --bending-weight 0.01");
  EXPECT_EQ(listed.at("variances"), given.at("variances"));
  EXPECT_EQ(listed.at("logarithms").size(), 3u);
}

TEST_F(CliPgaTest, ScenesRunThePgaAndProjectTasks) {
  const ToolRun saved = RunTool("pga " + shapes + " --steps 2 --base " + dir +
                                "/c.obj --weights 1 2 1 --quiet "
                                "--save-scene " +
                                dir + "/pga.json --out " + dir + "/flags");
  ASSERT_EQ(saved.exit_code, 0) << saved.err;
  const nlohmann::json run = RunToolJson("run " + dir + "/pga.json --out " + dir + "/scene");
  const nlohmann::json flags = nlohmann::json::parse(testing::ReadFile(dir + "/flags/summary.json"));
  EXPECT_EQ(run.at("variances"), flags.at("variances"));
  EXPECT_EQ(run.at("rank"), 2);  // at an input: its logarithm vanishes
  const ToolRun project = RunTool("project " + dir + "/a.obj --model " + dir +
                                  "/scene/model --modes 2 --quiet "
                                  "--save-scene " +
                                  dir + "/project.json");
  ASSERT_EQ(project.exit_code, 0) << project.err;
  const nlohmann::json scene_project = RunToolJson("run " + dir + "/project.json");
  EXPECT_EQ(scene_project.at("modes"), 2);
  EXPECT_GT(scene_project.at("error").get<double>(), 0.0);
}

void ExpectFailsWritingNothing(const std::string& args, const std::string& part, const std::string& out) {
  const ToolRun run = RunTool(args + " --quiet --out " + out);
  EXPECT_EQ(run.exit_code, 1) << args;
  EXPECT_NE(run.err.find(part), std::string::npos) << args << ": " << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_FALSE(fs::exists(out)) << args;
}

TEST_F(CliPgaTest, BadInputExitsWithOneLineAndWritesNothing) {
  const std::string out = dir + "/never";
  ExpectFailsWritingNothing("pga " + dir + "/a.obj", "at least 2 shapes", out);
  ExpectFailsWritingNothing("pga " + shapes + " --base " + dir + "/other.obj", "other.obj", out);
  ExpectFailsWritingNothing("pga " + shapes + " --modes 3", "--modes must be between 1 and 2", out);
  ExpectFailsWritingNothing("pga " + shapes + " " + dir + "/other.obj", "other.obj", out);
  ExpectFailsWritingNothing("pga " + shapes + " --weights 1 2", "2 weights for 3 shapes", out);
  ExpectFailsWritingNothing("pga " + shapes + " --weights 1 -2 1", ">= 0", out);
  ExpectFailsWritingNothing("project " + dir + "/a.obj --model " + dir + "/absent", "no such model folder", out);
  ExpectFailsWritingNothing("project " + dir + "/a.obj --model " + dir, "no model.json", out);
  ASSERT_EQ(RunTool("pga " + shapes + " --steps 1 --quiet --out " + dir + "/m").exit_code, 0);
  ExpectFailsWritingNothing("project " + dir + "/other.obj --model " + dir + "/m/model", "other.obj", out);
  ExpectFailsWritingNothing("project " + dir + "/a.obj --model " + dir + "/m/model --modes 3",
                            "between 1 and the model's 2 modes", out);
}

}  // namespace
}  // namespace shellspace
