// Scene files end to end: every shipped scene runs and gives what the same
// computation from flags gives; --save-scene round trips; malformed scenes fail with
// one line naming the cause and write nothing; the reported model sizes.
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <utility>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "test_util.h"

namespace shellspace {
namespace {

using testing::RunTool;
using testing::ToolRun;

nlohmann::json RunJson(const std::string& args) {
  const ToolRun run = RunTool(args + " --json");
  EXPECT_EQ(run.exit_code, 0) << args << ": " << run.err;
  return run.exit_code == 0 ? nlohmann::json::parse(run.out) : nlohmann::json::object();
}

std::string Scene(const std::string& name) { return testing::DataPath("scenes/" + name); }

void WriteFile(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

// The results that must agree between two runs of one computation (not the timings).
void ExpectSameInterpolation(const nlohmann::json& a, const nlohmann::json& b) {
  for (const char* key : {"path_energy", "length", "el_residual", "iterations", "steps", "fixed_vertices", "model"})
    EXPECT_EQ(a.at(key), b.at(key)) << key;
}

TEST(CliScene, ShippedScenesMatchTheFlags) {
  const std::string dir = testing::TempDir();
  {
    const nlohmann::json scene = RunJson("run " + Scene("energy_plate.json"));
    const nlohmann::json flags =
        RunJson("energy " + testing::DataPath("plate.obj") + " " + testing::DataPath("plate_rolled.obj") +
                " --bending-weight 0.01");
    for (const char* key : {"membrane", "bending", "total", "model"}) EXPECT_EQ(scene.at(key), flags.at(key)) << key;
  }
  {
    WriteFile(dir + "/corners.txt", "0 20 420 440\n");
    const nlohmann::json scene = RunJson("run " + Scene("interpolate_plate.json") + " --out " + dir + "/a");
    const nlohmann::json flags = RunJson("interpolate " + testing::DataPath("plate.obj") + " " +
                                         testing::DataPath("plate_bent.obj") + " --steps 4 --fixed " + dir +
                                         "/corners.txt --out " + dir + "/b");
    ExpectSameInterpolation(scene, flags);
    EXPECT_TRUE(scene.at("converged").get<bool>());
    EXPECT_EQ(scene.at("fixed_vertices").get<int>(), 4);
    for (const char* name : {"shape_01.obj", "shape_02.obj", "shape_03.obj"})
      EXPECT_EQ(testing::ReadFile(dir + "/a/" + name), testing::ReadFile(dir + "/b/" + name)) << name;
  }
  {
    const nlohmann::json scene = RunJson("run " + Scene("interpolate_hexagon_local.json"));
    const nlohmann::json flags = RunJson("interpolate " + testing::DataPath("hexagon.obj") + " " +
                                         testing::DataPath("hexagon_bump.obj") +
                                         " --steps 2 --bending-weight 0.01 --free-ring 165 5");
    ExpectSameInterpolation(scene, flags);
    // 91 vertices within 5 rings of the centre of the 10-ring hexagon are free.
    EXPECT_EQ(scene.at("fixed_vertices").get<int>(), 331 - 91);
  }
  {
    const nlohmann::json scene = RunJson("run " + Scene("extrapolate_hexagon.json"));
    const nlohmann::json flags = RunJson("extrapolate --steps 4");  // the built-in example: 0.1 of the way
    ASSERT_EQ(scene.at("steps").size(), 4u);
    for (size_t k = 0; k < 4; ++k)
      for (const char* key : {"membrane", "bending", "iterations", "residual"})
        EXPECT_EQ(scene.at("steps")[k].at(key), flags.at("steps")[k].at(key)) << key;
    EXPECT_EQ(scene.at("initial"), flags.at("initial"));
  }
}

TEST(CliScene, ReducedModelMatchesTheFullModelWithFewerBlocks) {
  const std::string ab = testing::DataPath("hexagon.obj") + " " + testing::DataPath("hexagon_bump.obj");
  for (const std::string solver : {"newton", "ceres"}) {
    // Tight tolerances (Ceres' Gauss-Newton steps stall near 1e-9 of the blend's EL).
    const std::string tolerance = solver == "newton" ? "1e-12" : "1e-8";
    const std::string args =
        "interpolate " + ab + " --steps 2 --free-ring 165 4 --tolerance " + tolerance + " --solver " + solver;
    const nlohmann::json reduced = RunJson(args);
    const nlohmann::json full = RunJson(args + " --full-model");
    const double e = full.at("path_energy").get<double>();
    EXPECT_NEAR(reduced.at("path_energy").get<double>(), e, 1e-12 * e) << solver;
    const nlohmann::json& m = reduced.at("model").at("modelled");
    const nlohmann::json& f = full.at("model").at("modelled");
    EXPECT_EQ(m.at("variables"), f.at("variables"));
    EXPECT_EQ(f.at("membrane_blocks"), reduced.at("model").at("full").at("membrane_blocks"));
    EXPECT_LT(3 * m.at("membrane_blocks").get<long long>(), f.at("membrane_blocks").get<long long>()) << solver;
    EXPECT_LT(3 * m.at("bending_blocks").get<long long>(), f.at("bending_blocks").get<long long>()) << solver;
    EXPECT_LT(m.at("vertices").get<long long>(), f.at("vertices").get<long long>()) << solver;
  }
}

TEST(CliScene, MembraneOnlyAndBendingOnlyModelNoBlocksOfTheOtherTerm) {
  const std::string dir = testing::TempDir();
  const std::string shapes = R"("shapes": [")" + testing::DataPath("plate.obj") + R"(", ")" +
                             testing::DataPath("plate_rolled.obj") + R"("])";
  WriteFile(dir + "/bending.json", R"({"task": "energy", "terms": "bending", )" + shapes + "}");
  WriteFile(dir + "/membrane.json", R"({"task": "energy", "terms": "membrane", )" + shapes + "}");
  const nlohmann::json both = RunJson("energy " + testing::DataPath("plate.obj") + " " + testing::DataPath("plate_rolled.obj"));
  const nlohmann::json bending = RunJson("run " + dir + "/bending.json");
  const nlohmann::json membrane = RunJson("run " + dir + "/membrane.json");
  EXPECT_EQ(bending.at("model").at("modelled").at("membrane_blocks").get<int>(), 0);
  EXPECT_EQ(bending.at("model").at("modelled").at("bending_blocks").get<int>(), 1160);  // interior edges of the plate
  EXPECT_EQ(bending.at("membrane").get<double>(), 0.0);
  EXPECT_EQ(bending.at("bending"), both.at("bending"));
  EXPECT_EQ(membrane.at("model").at("modelled").at("bending_blocks").get<int>(), 0);
  EXPECT_EQ(membrane.at("bending").get<double>(), 0.0);
  EXPECT_EQ(membrane.at("membrane"), both.at("membrane"));
  // Interpolation with the membrane only: no bending block in the model.
  const nlohmann::json path = RunJson("interpolate " + testing::DataPath("hexagon.obj") + " " +
                                      testing::DataPath("hexagon_bump.obj") + " --steps 2 --terms membrane --free-ring 165 4");
  EXPECT_EQ(path.at("model").at("modelled").at("bending_blocks").get<int>(), 0);
  EXPECT_EQ(path.at("model").at("full").at("bending_blocks").get<int>(), 0);
  EXPECT_GT(path.at("model").at("modelled").at("membrane_blocks").get<int>(), 0);
  EXPECT_EQ(path.at("material").at("bending_weight").get<double>(), 0.0);
}

TEST(CliScene, SaveSceneRoundTrips) {
  const std::string dir = testing::TempDir();
  const std::string args = "interpolate " + testing::DataPath("hexagon.obj") + " " +
                           testing::DataPath("hexagon_bump.obj") +
                           " --steps 2 --thickness 0.1 --free-ring 165 4 --fixed-ring 165 0 --linear-solver cholesky";
  const nlohmann::json direct = RunJson(args + " --save-scene " + dir + "/saved.json");
  const nlohmann::json saved = nlohmann::json::parse(testing::ReadFile(dir + "/saved.json"));
  EXPECT_EQ(saved.at("task"), "interpolate");
  EXPECT_EQ(saved.at("material").at("thickness").get<double>(), 0.1);
  EXPECT_EQ(saved.at("solver").at("linear_solver"), "cholesky");
  EXPECT_EQ(saved.at("free").at("rings")[0].at("n").get<int>(), 4);
  ExpectSameInterpolation(direct, RunJson("run " + dir + "/saved.json"));
  // The same for extrapolation and energy.
  const nlohmann::json shot = RunJson("extrapolate --steps 2 --reuse-factorization --save-scene " + dir + "/shot.json");
  const nlohmann::json rerun = RunJson("run " + dir + "/shot.json");
  EXPECT_EQ(shot.at("steps")[1].at("membrane"), rerun.at("steps")[1].at("membrane"));
  EXPECT_EQ(nlohmann::json::parse(testing::ReadFile(dir + "/shot.json")).at("first_step").get<double>(), 0.1);
  const std::string e = "energy " + testing::DataPath("plate.obj") + " " + testing::DataPath("plate_bent.obj") + " --mu 2";
  const nlohmann::json energy = RunJson(e + " --save-scene " + dir + "/e.json");  // first: writes e.json
  EXPECT_EQ(energy.at("total"), RunJson("run " + dir + "/e.json").at("total"));
}

TEST(CliScene, MalformedScenesFailWithOneLineAndWriteNothing) {
  const std::string dir = testing::TempDir();
  const std::string plate = testing::DataPath("plate.obj"), bent = testing::DataPath("plate_bent.obj");
  const std::string shapes = R"("shapes": [")" + plate + R"(", ")" + bent + R"("])";
  auto interpolate = [&](const std::string& rest) {
    return R"({"task": "interpolate", "steps": 2, )" + shapes + (rest.empty() ? "" : ", " + rest) + "}";
  };
  const std::vector<std::pair<std::string, std::string>> cases = {
      {R"({"task": "interpolate", "steps": 2,, })", "syntax error"},
      {interpolate(R"("stepz": 3)"), "stepz: unknown key"},
      {interpolate(R"("solver": {"methd": "newton"})"), "solver.methd: unknown key"},
      {interpolate(R"("material": {"mu": "one"})"), "material.mu: expected a number"},
      {interpolate(R"("fixed": {"indices": 3})"), "fixed.indices: expected an array"},
      {interpolate(R"("material": {"mu": -1})"), "material.mu: must be > 0"},
      {interpolate(R"("solver": {"continuation": 99})"), "solver.continuation: must be in [-1, 12]"},
      {interpolate(R"("fixed": {"indices": [5, 100000]})"), "fixed.indices: vertex 100000 out of range"},
      {interpolate(R"("free": {"indices": []})"), "empty free set"},
      {interpolate(R"("fixed": {"boundary": true}, "free": {"rings": [{"vertex": 0, "n": 0}]})"), "empty free set"},
      {interpolate(R"("terms": "bending")"), "terms: 'bending' alone"},
      {interpolate(R"("material": {"bending_weight": 1, "thickness": 1})"), "material.thickness"},
      {R"({"task": "interpolate", "steps": 0, )" + shapes + "}", "steps: must be in [1, 100000]"},
      {R"({"task": "interpolate", "shapes": [")" + plate + R"("]})", "shapes: expected 2 mesh files"},
      {R"({"task": "interpolate", "shapes": ["nonexistent.obj", ")" + bent + R"("]})", "nonexistent.obj: no such file"},
      {R"({"task": "interpolate", "shapes": [")" + plate + R"(", ")" + testing::DataPath("hexagon.obj") + R"("]})",
       "hexagon.obj"},  // another connectivity
      {R"({"task": "transmogrify", )" + shapes + "}", "task: 'transmogrify' is not one of"},
      {R"({)" + shapes + "}", "task: missing"},
      {R"({"task": "energy", "steps": 3, )" + shapes + "}", "steps: unknown key"},
      {R"([1, 2])", "a scene is a JSON object"},
  };
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string file = dir + "/bad" + std::to_string(i) + ".json";
    WriteFile(file, cases[i].first);
    const std::string out = dir + "/out" + std::to_string(i);
    const ToolRun run = RunTool("run " + file + " --out " + out);
    EXPECT_EQ(run.exit_code, 1) << cases[i].first << ": " << run.err;
    EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
    EXPECT_NE(run.err.find(cases[i].second), std::string::npos) << cases[i].first << ": " << run.err;
    EXPECT_NE(run.err.find("bad" + std::to_string(i) + ".json"), std::string::npos) << run.err;  // names the file
    EXPECT_TRUE(run.out.empty()) << run.out;
    EXPECT_FALSE(std::filesystem::exists(out)) << cases[i].first;
  }
  const ToolRun missing = RunTool("run " + dir + "/no_such_scene.json");
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("no_such_scene.json: cannot open"), std::string::npos) << missing.err;
}

}  // namespace
}  // namespace shellspace
