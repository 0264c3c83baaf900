// The command-line tool end to end: output, JSON keys and values, exit codes and
// one-line error messages.
#include <algorithm>
#include <array>
#include <cstdlib>
#include <iterator>
#include <sys/wait.h>
#include <cstdio>
#include <fstream>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "shellspace/elastic_energy.h"
#include "shellspace/types.h"
#include "shellspace/shape.h"
#include "cli_test_util.h"
#include "test_util.h"

namespace shellspace {
namespace {

using testing::RunTool;
using testing::ToolRun;

int CountLines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

// `scene` with solver.levels "many", written to `path` and run: a one-line error that
// names the key.
void ExpectBadLevelsInSceneRefused(nlohmann::json scene, const std::string& path) {
  scene["solver"]["levels"] = "many";
  std::ofstream(path) << scene.dump();
  const ToolRun bad = RunTool("run " + path);
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_EQ(CountLines(bad.err), 1) << bad.err;
  EXPECT_NE(bad.err.find("levels"), std::string::npos) << bad.err;
}


TEST(Cli, EnergyJsonMatchesLibrary) {
  const std::string a = testing::DataPath("plate.obj"), b = testing::DataPath("plate_rolled.obj");
  const ToolRun run = RunTool("energy " + a + " " + b + " --bending-weight 0.01 --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  const Shape shape = LoadShape(a);
  const EnergySplit expected =
      ElasticEnergy(shape.topology, shape.positions, LoadCompatiblePositions(b, shape.topology), Material{1, 1, 0.01});
  // JSON carries full double precision.
  EXPECT_EQ(j.at("membrane").get<double>(), expected.membrane);
  EXPECT_EQ(j.at("bending").get<double>(), expected.bending);
  EXPECT_EQ(j.at("total").get<double>(), expected.total);
  EXPECT_EQ(j.at("vertices").get<int>(), 441);
  EXPECT_EQ(j.at("faces").get<int>(), 800);
  EXPECT_NEAR(j.at("membrane").get<double>() + j.at("bending").get<double>(), j.at("total").get<double>(), 1e-12 * expected.total);
}

TEST(Cli, ThicknessIsBendingWeightSquared) {
  const std::string ab = testing::DataPath("hexagon.obj") + " " + testing::DataPath("hexagon_bump.obj");
  const ToolRun by_thickness = RunTool("energy " + ab + " --thickness 0.1 --json");
  const ToolRun by_weight = RunTool("energy " + ab + " --bending-weight 0.01 --json");
  ASSERT_EQ(by_thickness.exit_code, 0) << by_thickness.err;
  EXPECT_NEAR(nlohmann::json::parse(by_thickness.out).at("total").get<double>(),
              nlohmann::json::parse(by_weight.out).at("total").get<double>(), 1e-14);
}

TEST(Cli, ErrorsAreOneLineWithNonZeroExit) {
  const std::string plate = testing::DataPath("plate.obj");
  const std::array<std::pair<std::string, std::string>, 6> cases = {{
      {"energy " + plate + " /nonexistent/x.obj", "/nonexistent/x.obj"},
      {"energy " + plate + " " + testing::DataPath("hexagon.obj"), "hexagon.obj"},  // other connectivity
      {"energy " + plate + " " + plate + " --mu -1", "mu"},
      {"energy " + plate + " " + plate + " --thickness 0.1 --bending-weight 0.1", "excludes"},
      {"energy " + plate, "DEFORMED"},
      {"nosuchcommand", "nosuchcommand"},
  }};
  for (const auto& [args, needle] : cases) {
    const ToolRun run = RunTool(args);
    EXPECT_NE(run.exit_code, 0) << args;
    EXPECT_EQ(CountLines(run.err), 1) << args << ": " << run.err;
    EXPECT_NE(run.err.find(needle), std::string::npos) << args << ": " << run.err;
    EXPECT_TRUE(run.out.empty()) << args;
  }
}

TEST(Cli, InterpolateExampleWritesPathAndSummary) {
  const std::string dir = testing::TempDir() + "/out";
  const ToolRun run = RunTool("interpolate --steps 2 --json --out " + dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  for (const char* key : {"path_energy", "length", "steps", "iterations", "el_residual", "seconds"})
    EXPECT_TRUE(j.contains(key)) << key;
  EXPECT_TRUE(j.at("converged").get<bool>());
  ASSERT_EQ(j.at("steps").size(), 2u);
  EXPECT_TRUE(j.at("steps")[0].contains("membrane") && j.at("steps")[0].contains("bending"));
  // E = K sum W_k = (1/K) sum_k (K^2 W_k): the dissipations add up to K E.
  double sum = 0;
  for (const auto& step : j.at("steps")) sum += step.at("membrane").get<double>() + step.at("bending").get<double>();
  EXPECT_NEAR(sum / 2, j.at("path_energy").get<double>(), 1e-12 * sum);
  // The files: shape_00 .. shape_02 and summary.json, which equals the printed one.
  for (const char* name : {"shape_00.obj", "shape_01.obj", "shape_02.obj", "summary.json"})
    EXPECT_TRUE(std::ifstream(dir + "/" + name).good()) << name;
  std::ifstream summary(dir + "/summary.json");
  EXPECT_EQ(nlohmann::json::parse(summary).at("path_energy"), j.at("path_energy"));
  // The end shapes are written unchanged.
  const Shape a = LoadShape(testing::DataPath("plate.obj"));
  EXPECT_EQ(LoadCompatiblePositions(dir + "/shape_00.obj", a.topology), a.positions);
}

TEST(Cli, InterpolateHonorsFixedFileAndRejectsBadInput) {
  const std::string dir = testing::TempDir();
  {
    std::ofstream fixed(dir + "/fixed.txt");
    fixed << "# corners of the plate\n0 20\n420 440\n";
  }
  const std::string ab = testing::DataPath("plate.obj") + " " + testing::DataPath("plate_bent.obj");
  const ToolRun run = RunTool("interpolate " + ab + " --steps 2 --json --fixed " + dir + "/fixed.txt --out " + dir + "/o");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(nlohmann::json::parse(run.out).at("fixed_vertices").get<int>(), 4);
  const Shape a = LoadShape(testing::DataPath("plate.obj"));
  const Positions b = LoadCompatiblePositions(testing::DataPath("plate_bent.obj"), a.topology);
  const Positions mid = LoadCompatiblePositions(dir + "/o/shape_01.obj", a.topology);
  for (int v : {0, 20, 420, 440}) {
    const Eigen::RowVector3d expected = 0.5 * (a.positions.row(v) + b.row(v));
    EXPECT_EQ(mid.row(v), expected) << v;
  }
  {
    std::ofstream bad(dir + "/bad.txt");
    bad << "0 1 x\n";
  }
  for (const auto& [args, needle] : std::vector<std::pair<std::string, std::string>>{
           {"interpolate " + ab + " --steps 0", "steps"},
           {"interpolate " + ab + " --fixed " + dir + "/bad.txt", "bad.txt"},
           {"interpolate " + ab + " --solver magic", "solver"},
           {"interpolate " + testing::DataPath("plate.obj"), "neither"}}) {
    const ToolRun r = RunTool(args);
    EXPECT_NE(r.exit_code, 0) << args;
    EXPECT_EQ(CountLines(r.err), 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
  }
}

TEST(Cli, ExtrapolateExampleAndExitCodes) {
  const std::string dir = testing::TempDir() + "/out";
  const ToolRun run = RunTool("extrapolate --steps 3 --json --out " + dir);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  ASSERT_EQ(j.at("steps").size(), 3u);
  for (const auto& step : j.at("steps"))
    for (const char* key : {"membrane", "bending", "iterations", "residual", "seconds"}) EXPECT_TRUE(step.contains(key)) << key;
  for (const char* name : {"shape_00.obj", "shape_04.obj", "summary.json"})
    EXPECT_TRUE(std::ifstream(dir + "/" + name).good()) << name;
  // A step that cannot converge in one iteration: exit 3, one line, nothing written
  // (the output policy; tests/test_cli_policy.cc).
  const std::string s01 = testing::DataPath("hexagon.obj") + " " + testing::DataPath("hexagon_bump.obj");
  const ToolRun failed = RunTool("extrapolate " + s01 +
                                   " --steps 1 --max-iterations 1 --max-quasi-newton-iterations 1 --quiet --out " +
                                   dir + "2");
  EXPECT_EQ(failed.exit_code, 3) << failed.err;
  EXPECT_EQ(CountLines(failed.err), 1) << failed.err;
  EXPECT_FALSE(std::ifstream(dir + "2/summary.json").good());
  const ToolRun only_one = RunTool("extrapolate " + testing::DataPath("hexagon.obj"));
  EXPECT_NE(only_one.exit_code, 0);
  EXPECT_NE(only_one.err.find("neither"), std::string::npos) << only_one.err;
  EXPECT_EQ(RunTool("extrapolate " + s01 + " --steps 0").exit_code, 1);
}

TEST(Cli, InterpolateTimeLimit) {
  // A spent limit: not converged (exit 3), termination time_limit in the summary, and
  // the scene keeps the setting.
  const std::string scene = testing::TempDir() + "/time_limit_scene.json";
  const ToolRun run = RunTool("interpolate --steps 2 --json --keep-unconverged --time-limit 1e-9 --out " +
                              testing::TempDir() + "/time_limit --save-scene " + scene);
  EXPECT_EQ(run.exit_code, 3) << run.err;
  const nlohmann::json j = nlohmann::json::parse(run.out);
  EXPECT_FALSE(j.at("converged").get<bool>());
  EXPECT_EQ(j.at("termination"), "time_limit");
  EXPECT_NE(j.at("message").get<std::string>().find("time limit"), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(testing::ReadFile(scene)).at("solver").at("time_limit").get<double>(), 1e-9);
  const ToolRun negative = RunTool("interpolate --steps 2 --time-limit -1");
  EXPECT_EQ(negative.exit_code, 2) << negative.err;  // a usage error
  EXPECT_EQ(CountLines(negative.err), 1) << negative.err;
  EXPECT_NE(negative.err.find("--time-limit"), std::string::npos) << negative.err;
}

TEST(Cli, ShippedDataIsWhatTheGeneratorWrites) {
  const std::string dir = testing::TempDir();
  ASSERT_EQ(std::system((std::string(SHELLSPACE_MAKE_DATA) + " --out " + dir + " > /dev/null").c_str()), 0);
  for (const char* name : {"plate.obj", "plate_rolled.obj", "plate_bent.obj", "plate_bump.obj", "hexagon.obj",
                           "hexagon_bump.obj", "cylinder.obj", "cylinder_twisted.obj", "sphere.obj", "face.obj",
                           "face_smile.obj", "collection/shapes.txt", "collection/flat.obj", "collection/bent_x.obj",
                           "collection/bent_x_more.obj", "collection/bent_x_down.obj", "collection/bent_y.obj",
                           "collection/bent_xy.obj", "collection/twisted.obj", "collection/twisted_more.obj",
                           "collection/twisted_back.obj", "collection/bent_twisted.obj", "spline/key_0_flat.obj",
                           "spline/key_1_bent_up.obj", "spline/key_2_bent_down.obj", "spline/key_3_twisted.obj",
                           "face_disgust.obj", "paper/helix.obj", "paper/helix_twisted.obj", "paper/hexagon_bent.obj",
                           "paper/hexagon_twisted.obj"}) {
    std::ifstream a(dir + "/" + name), b(testing::DataPath(name));
    ASSERT_TRUE(a && b) << name;
    EXPECT_TRUE(std::equal(std::istreambuf_iterator<char>(a), {}, std::istreambuf_iterator<char>(b))) << name;
  }
}

TEST(Cli, InterpolateLevels) {
  // Bad values: one line naming the flag (or the scene key), nothing on stdout.
  for (const char* bad : {"0", "13", "two", "2.5", ""}) {
    const ToolRun run = RunTool(std::string("interpolate --steps 2 --levels '") + bad + "'");
    EXPECT_NE(run.exit_code, 0) << bad;
    EXPECT_EQ(CountLines(run.err), 1) << bad << ": " << run.err;
    EXPECT_NE(run.err.find("--levels"), std::string::npos) << bad << ": " << run.err;
    EXPECT_TRUE(run.out.empty()) << bad;
  }
  // Two levels on the shipped plate: the same geodesic as one, with a report per level.
  const nlohmann::json one = testing::RunToolJson("interpolate --steps 2 --json --levels 1");
  const std::string scene = testing::TempDir() + "/scene.json";
  const nlohmann::json two = testing::RunToolJson("interpolate --steps 2 --json --levels 2 --save-scene " + scene);
  ASSERT_FALSE(one.empty() || two.empty());
  EXPECT_FALSE(one.contains("levels"));
  ASSERT_TRUE(two.contains("levels"));
  ASSERT_EQ(two.at("levels").size(), 2u);
  EXPECT_EQ(two.at("levels")[0].at("vertices").get<int>(), 441);
  EXPECT_LT(two.at("levels")[1].at("vertices").get<int>(), 441);
  EXPECT_TRUE(two.at("converged").get<bool>());
  EXPECT_NEAR(two.at("path_energy").get<double>(), one.at("path_energy").get<double>(),
              1e-8 * one.at("path_energy").get<double>());
  // The scene keeps the setting, and a bad scene value is a one-line error too.
  nlohmann::json saved = nlohmann::json::parse(testing::ReadFile(scene));
  EXPECT_EQ(saved.at("solver").at("levels"), 2);
  const nlohmann::json replayed = testing::RunToolJson("run " + scene);
  ASSERT_FALSE(replayed.empty());
  EXPECT_EQ(replayed.at("path_energy"), two.at("path_energy"));
  ExpectBadLevelsInSceneRefused(saved, scene);
}


TEST(Cli, ExtrapolateLevels) {
  for (const char* bad : {"0", "13", "two", ""}) {
    const ToolRun run = RunTool(std::string("extrapolate --steps 1 --levels '") + bad + "'");
    EXPECT_NE(run.exit_code, 0) << bad;
    EXPECT_EQ(CountLines(run.err), 1) << bad << ": " << run.err;
    EXPECT_NE(run.err.find("--levels"), std::string::npos) << bad << ": " << run.err;
    EXPECT_TRUE(run.out.empty()) << bad;
  }
  // The shipped plate (441 vertices) and a tenth of its bump, two levels (the second
  // decimated): every step's root to the single-level tolerance, a report per level.
  const std::string scene = testing::TempDir() + "/extrapolate_levels.json";
  nlohmann::json written = {{"task", "extrapolate"},
                            {"shapes", {testing::DataPath("plate.obj"), testing::DataPath("plate_bump.obj")}},
                            {"first_step", 0.1},
                            {"steps", 2},
                            {"solver", {{"levels", 2}}}};
  std::ofstream(scene) << written.dump();
  const nlohmann::json two = testing::RunToolJson("run " + scene);
  written["solver"]["levels"] = 1;
  std::ofstream(scene) << written.dump();
  const nlohmann::json one = testing::RunToolJson("run " + scene);
  ASSERT_FALSE(one.empty() || two.empty());
  EXPECT_TRUE(two.at("converged").get<bool>());
  ASSERT_EQ(two.at("steps").size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const nlohmann::json& step = two.at("steps")[k];
    EXPECT_FALSE(one.at("steps")[k].contains("levels"));
    ASSERT_TRUE(step.contains("levels"));
    ASSERT_EQ(step.at("levels").size(), 2u);
    EXPECT_EQ(step.at("levels")[0].at("vertices").get<int>(), 441);
    EXPECT_LT(step.at("levels")[1].at("vertices").get<int>(), 441);
    EXPECT_LE(step.at("residual").get<double>(), step.at("tolerance").get<double>());
    EXPECT_EQ(step.at("prolonged_start").get<bool>(), step.at("start_fallback").get<std::string>().empty());
    EXPECT_NEAR(step.at("total").get<double>(), one.at("steps")[k].at("total").get<double>(),
                1e-8 * one.at("steps")[k].at("total").get<double>());
  }
  ExpectBadLevelsInSceneRefused(written, scene);
}

}  // namespace
}  // namespace shellspace
