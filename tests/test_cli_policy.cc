// The output policy of the solving commands (README "Exit codes", OutputFolder in
// apps/commands/commands.h): a run that does not converge exits 3 with one error line
// and leaves an existing --out folder byte for byte as it was; with
// --keep-unconverged (scene: output.keep_unconverged) it writes its outputs and its
// summary says "converged": false. Also `run --check`, on good and on hostile scenes.
#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace shellspace {
namespace {

using testing::RunTool;
using testing::ToolRun;

// Every file under `dir` (relative name -> contents).
std::map<std::string, std::string> Snapshot(const std::string& dir) {
  std::map<std::string, std::string> files;
  for (const auto& entry : std::filesystem::recursive_directory_iterator(dir))
    if (entry.is_regular_file())
      files[std::filesystem::relative(entry.path(), dir).string()] = testing::ReadFile(entry.path().string());
  return files;
}

int CountLines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

const std::string kHexagons = testing::DataPath("hexagon.obj") + " " + testing::DataPath("hexagon_bump.obj");

// A converged run fills DIR; the same computation cut off after one iteration must not
// touch it, and with --keep-unconverged must write its summary with converged: false.
void ExpectPolicy(const std::string& command, const std::string& cut_off, const std::string& shape_file) {
  const std::string dir = testing::TempDir() + "/out";
  const ToolRun good = RunTool(command + " --quiet --out " + dir);
  ASSERT_EQ(good.exit_code, 0) << command << ": " << good.err;
  const std::map<std::string, std::string> before = Snapshot(dir);
  ASSERT_TRUE(before.count("summary.json") && before.count(shape_file)) << command;
  ASSERT_TRUE(nlohmann::json::parse(before.at("summary.json")).at("converged").get<bool>());

  const ToolRun failed = RunTool(command + " " + cut_off + " --quiet --out " + dir);
  EXPECT_EQ(failed.exit_code, 3) << command << ": " << failed.err;
  EXPECT_EQ(CountLines(failed.err), 1) << failed.err;
  EXPECT_NE(failed.err.find("did not converge"), std::string::npos) << failed.err;
  EXPECT_NE(failed.err.find("nothing written to " + dir), std::string::npos) << failed.err;
  EXPECT_EQ(Snapshot(dir), before) << command << ": a failed run changed " << dir;

  const ToolRun kept = RunTool(command + " " + cut_off + " --keep-unconverged --quiet --out " + dir);
  EXPECT_EQ(kept.exit_code, 3) << command << ": " << kept.err;
  EXPECT_EQ(CountLines(kept.err), 1) << kept.err;
  EXPECT_NE(kept.err.find("wrote the unconverged result to " + dir), std::string::npos) << kept.err;
  const std::map<std::string, std::string> after = Snapshot(dir);
  ASSERT_TRUE(after.count("summary.json") && after.count(shape_file));
  EXPECT_FALSE(nlohmann::json::parse(after.at("summary.json")).at("converged").get<bool>());
}

TEST(CliPolicy, UnconvergedInterpolationLeavesOutputAlone) {
  ExpectPolicy("interpolate " + kHexagons + " --steps 2", "--max-iterations 1 --no-coarse-to-fine --continuation 0",
               "shape_01.obj");
}

TEST(CliPolicy, UnconvergedExtrapolationLeavesOutputAlone) {
  ExpectPolicy("extrapolate " + kHexagons + " --steps 1", "--max-iterations 1 --max-quasi-newton-iterations 1",
               "shape_02.obj");
}

TEST(CliPolicy, UnconvergedDistanceMatrixLeavesOutputAlone) {
  ExpectPolicy("distances " + kHexagons + " --steps 2", "--max-iterations 1", "distances.csv");
}

TEST(CliPolicy, UnconvergedSplineLeavesOutputAlone) {
  ExpectPolicy("spline " + testing::DataPath("spline/key_0_flat.obj") + " " + testing::DataPath("spline/key_1_bent_up.obj") +
                   " " + testing::DataPath("spline/key_2_bent_down.obj") + " -M 2 --bending-weight 0.001",
               "--max-iterations 1", "shape_01.obj");
}

TEST(CliPolicy, SceneRunFollowsThePolicyAndItsKey) {
  const std::string dir = testing::TempDir();
  const std::string scene = dir + "/cut_off.json";
  auto write_scene = [&](bool keep) {
    nlohmann::json j = {{"task", "interpolate"},
                        {"shapes", {testing::DataPath("hexagon.obj"), testing::DataPath("hexagon_bump.obj")}},
                        {"steps", 2},
                        {"solver", {{"max_iterations", 1}, {"coarse_to_fine", false}, {"continuation", 0}}},
                        {"output", {{"dir", dir + "/out"}, {"quiet", true}, {"keep_unconverged", keep}}}};
    std::ofstream(scene) << j.dump(2);
  };
  std::filesystem::create_directories(dir + "/out");
  std::ofstream(dir + "/out/summary.json") << "{\"earlier\": true}\n";
  write_scene(false);
  const ToolRun failed = RunTool("run " + scene);
  EXPECT_EQ(failed.exit_code, 3) << failed.err;
  EXPECT_EQ(testing::ReadFile(dir + "/out/summary.json"), "{\"earlier\": true}\n");
  EXPECT_FALSE(std::filesystem::exists(dir + "/out/shape_01.obj"));
  // --keep-unconverged of `run` overrides the scene's false; the scene's true works alone.
  const ToolRun overridden = RunTool("run " + scene + " --keep-unconverged");
  EXPECT_EQ(overridden.exit_code, 3) << overridden.err;
  EXPECT_FALSE(nlohmann::json::parse(testing::ReadFile(dir + "/out/summary.json")).at("converged").get<bool>());
  std::filesystem::remove_all(dir + "/out");
  write_scene(true);
  EXPECT_EQ(RunTool("run " + scene).exit_code, 3);
  EXPECT_TRUE(std::filesystem::exists(dir + "/out/shape_01.obj"));
}

// An --out that cannot be written fails before the solve (no progress line is
// printed) with one error line, and the check leaves nothing behind; likewise a
// scene's output.dir.
TEST(CliPolicy, UnwritableOutputFailsBeforeTheRun) {
  const std::string dir = testing::TempDir();
  std::ofstream(dir + "/a_file") << "in the way\n";
  const std::string below_file = dir + "/a_file/out";
  const std::string plates = testing::DataPath("plate.obj") + " " + testing::DataPath("plate_bent.obj");
  for (const std::string command :
       {"interpolate " + plates + " --steps 4", "extrapolate " + kHexagons + " --steps 2",
        "mean " + kHexagons + " --geodesic --steps 2", "distances " + kHexagons + " --steps 2"}) {
    for (const std::string out : {below_file, dir + "/a_file"}) {
      const ToolRun run = RunTool(command + " --out " + out);
      EXPECT_EQ(run.exit_code, 1) << command << ": " << run.err;
      EXPECT_EQ(CountLines(run.err), 1) << command << ": " << run.err;
      EXPECT_NE(run.err.find(out + ": cannot create output folder"), std::string::npos) << run.err;
    }
  }
  const std::string scene = dir + "/s.json";
  std::ofstream(scene) << nlohmann::json{{"task", "interpolate"},
                                         {"shapes", {testing::DataPath("plate.obj"), testing::DataPath("plate_bent.obj")}},
                                         {"steps", 4},
                                         {"output", {{"dir", below_file}}}}
                              .dump();
  const ToolRun from_scene = RunTool("run " + scene);
  EXPECT_EQ(from_scene.exit_code, 1) << from_scene.err;
  EXPECT_EQ(CountLines(from_scene.err), 1) << from_scene.err;
  EXPECT_NE(from_scene.err.find(below_file + ": cannot create output folder"), std::string::npos) << from_scene.err;
  const ToolRun overridden = RunTool("run " + scene + " --quiet --out " + dir + "/good");
  EXPECT_EQ(overridden.exit_code, 0) << overridden.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/good/summary.json"));
  // The probes are gone: only what the test made is there.
  std::vector<std::string> names;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) names.push_back(entry.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"a_file", "good", "s.json"}));
}

TEST(CliPolicy, EverySolvingCommandTakesTheFlag) {
  for (const char* command : {"interpolate", "extrapolate", "transport", "combine", "holonomy", "triangle", "modes", "distances", "run"}) {
    const ToolRun help = RunTool(std::string(command) + " --help");
    EXPECT_EQ(help.exit_code, 0) << command;
    EXPECT_NE(help.out.find("--keep-unconverged"), std::string::npos) << command;
  }
}

TEST(CliPolicy, RunCheckValidatesWithoutRunning) {
  const std::string dir = testing::TempDir();
  const std::string scene = dir + "/s.json";
  std::ofstream(scene) << nlohmann::json{{"task", "interpolate"},
                                         {"shapes", {testing::DataPath("plate.obj"), testing::DataPath("plate_bent.obj")}},
                                         {"output", {{"dir", dir + "/out"}}}}
                              .dump();
  const ToolRun ok = RunTool("run --check " + scene);
  EXPECT_EQ(ok.exit_code, 0) << ok.err;
  EXPECT_NE(ok.out.find("a valid interpolate scene"), std::string::npos) << ok.out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out")) << "--check ran the computation";
  std::ofstream(scene) << nlohmann::json{{"task", "interpolate"},
                                         {"shapes", {testing::DataPath("plate.obj"), testing::DataPath("plate_bent.obj")}},
                                         {"solver", {{"methd", "newton"}}}}
                              .dump();
  const ToolRun bad = RunTool("run --check " + scene);
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("solver.methd: unknown key"), std::string::npos) << bad.err;
}

// Hostile scene text (the kinds of input fuzz/fuzz_scene_reader.cc generates) and every
// scene scripts/fuzz.sh ever found crashing the reader (tests/data/fuzz_regressions/
// scene_*.json): `run --check` rejects each with exit code 1 and one line naming the
// file, or accepts it; never a crash (exit code > 3 or a signal).
TEST(CliPolicy, HostileScenesFailCleanly) {
  const std::string dir = testing::TempDir();
  const std::string plate = testing::DataPath("plate.obj");
  std::vector<std::string> texts = {
      "",
      "\xff\xfe\x00garbage",
      "{\"task\": \"interpolate\", \"shapes\": [\"a\xc3\"]}",  // invalid UTF-8 in a string
      "[1, 2, 3]",
      "{\"task\": 7}",
      "{\"task\": \"interpolate\", \"shapes\": [\"" + plate + "\", \"" + plate + "\"], \"steps\": 1e300}",
      "{\"task\": \"interpolate\", \"shapes\": [\"" + plate + "\", \"" + plate + "\"], \"steps\": -0.5}",
      "{\"task\": \"interpolate\", \"shapes\": [\"" + plate + "\", \"" + plate +
          "\"], \"fixed\": {\"indices\": [18446744073709551615]}}",
      "{\"task\": \"interpolate\", \"shapes\": [\"" + plate + "\", \"" + plate +
          "\"], \"free\": {\"rings\": [{\"vertex\": 1, \"n\": 1e20}]}}",
      "{\"task\": \"energy\", \"shapes\": [\"" + plate + "\", \"" + plate + "\"], \"material\": {\"mu\": 1e999}}",
      std::string(100000, '[') + std::string(100000, ']'),
      "{\"task\": \"modes\", \"shapes\": [\"" + plate + "\"], \"modes\": 2147483648}",
  };
  const std::filesystem::path regressions = testing::DataPath("../tests/data/fuzz_regressions");
  for (const auto& entry : std::filesystem::directory_iterator(regressions))
    if (entry.path().extension() == ".json") texts.push_back(testing::ReadFile(entry.path().string()));
  for (size_t i = 0; i < texts.size(); ++i) {
    const std::string scene = dir + "/hostile_" + std::to_string(i) + ".json";
    std::ofstream(scene, std::ios::binary) << texts[i];
    const ToolRun run = RunTool("run --check " + scene);
    SCOPED_TRACE(texts[i].substr(0, 200));
    ASSERT_TRUE(run.exit_code == 0 || run.exit_code == 1) << "exit " << run.exit_code << ": " << run.err;
    if (run.exit_code == 1) {
      EXPECT_EQ(CountLines(run.err), 1) << run.err;
      EXPECT_NE(run.err.find(scene), std::string::npos) << run.err;
    }
  }
}

}  // namespace
}  // namespace shellspace
