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

#include "cli_test_util.h"

namespace shellspace {
namespace {

using testing::RunTool;
using testing::ToolRun;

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
    const nlohmann::json scene = testing::RunToolJson("run " + Scene("energy_plate.json"));
    const nlohmann::json flags =
        testing::RunToolJson("energy " + testing::DataPath("plate.obj") + " " + testing::DataPath("plate_rolled.obj") +
                " --bending-weight 0.01");
    for (const char* key : {"membrane", "bending", "total", "model"}) EXPECT_EQ(scene.at(key), flags.at(key)) << key;
  }
  {
    WriteFile(dir + "/corners.txt", "0 20 420 440\n");
    const nlohmann::json scene = testing::RunToolJson("run " + Scene("interpolate_plate.json") + " --out " + dir + "/a");
    const nlohmann::json flags = testing::RunToolJson("interpolate " + testing::DataPath("plate.obj") + " " +
                                         testing::DataPath("plate_bent.obj") + " --steps 4 --fixed " + dir +
                                         "/corners.txt --out " + dir + "/b");
    ExpectSameInterpolation(scene, flags);
    EXPECT_TRUE(scene.at("converged").get<bool>());
    EXPECT_EQ(scene.at("fixed_vertices").get<int>(), 4);
    for (const char* name : {"shape_01.obj", "shape_02.obj", "shape_03.obj"})
      EXPECT_EQ(testing::ReadFile(dir + "/a/" + name), testing::ReadFile(dir + "/b/" + name)) << name;
  }
  {
    const nlohmann::json scene = testing::RunToolJson("run " + Scene("interpolate_hexagon_local.json"));
    const nlohmann::json flags = testing::RunToolJson("interpolate " + testing::DataPath("hexagon.obj") + " " +
                                         testing::DataPath("hexagon_bump.obj") +
                                         " --steps 2 --bending-weight 0.01 --free-ring 165 5");
    ExpectSameInterpolation(scene, flags);
    // 91 vertices within 5 rings of the centre of the 10-ring hexagon are free.
    EXPECT_EQ(scene.at("fixed_vertices").get<int>(), 331 - 91);
  }
  {
    const nlohmann::json scene = testing::RunToolJson("run " + Scene("extrapolate_hexagon.json"));
    const nlohmann::json flags = testing::RunToolJson("extrapolate --steps 4");  // the built-in example: 0.1 of the way
    ASSERT_EQ(scene.at("steps").size(), 4u);
    for (size_t k = 0; k < 4; ++k)
      for (const char* key : {"membrane", "bending", "iterations", "residual"})
        EXPECT_EQ(scene.at("steps")[k].at(key), flags.at("steps")[k].at(key)) << key;
    EXPECT_EQ(scene.at("initial"), flags.at("initial"));
  }
}

// The results of a ladder run that must agree between two runs of one computation:
// energies, displacement, per-rung iterations and residuals (not the timings).
void ExpectSameLadder(const nlohmann::json& a, const nlohmann::json& b) {
  for (const char* key : {"transported_energy", "max_displacement", "converged", "steps_K", "epsilon",
                          "fixed_vertices", "material", "solver"})
    EXPECT_EQ(a.at(key), b.at(key)) << key;
  ASSERT_EQ(a.at("rungs").size(), b.at("rungs").size());
  for (size_t n = 0; n < a.at("rungs").size(); ++n)
    for (const char* part : {"diagonal", "half"})
      for (const char* key : {"iterations", "el_residual"})
        EXPECT_EQ(a.at("rungs")[n].at(part).at(key), b.at("rungs")[n].at(part).at(key)) << n << " " << part << key;
}

// The files a run lists (by name) are the same in both runs' folders, byte for byte.
void ExpectSameFiles(const nlohmann::json& a_files, const nlohmann::json& b_files) {
  ASSERT_EQ(a_files.size(), b_files.size());
  ASSERT_FALSE(a_files.empty());
  for (size_t i = 0; i < a_files.size(); ++i) {
    const std::string a = a_files[i].get<std::string>(), b = b_files[i].get<std::string>();
    EXPECT_EQ(std::filesystem::path(a).filename(), std::filesystem::path(b).filename());
    EXPECT_EQ(testing::ReadFile(a), testing::ReadFile(b)) << a;
  }
}

// The shipped ladder and eigenmode scenes are the commands' built-in examples.
TEST(CliScene, ShippedTransportSceneIsTheExample) {
  const std::string dir = testing::TempDir();
  const nlohmann::json scene = testing::RunToolJson("run " + Scene("transport_plate.json") + " --out " + dir + "/a");
  const nlohmann::json flags = testing::RunToolJson("transport --out " + dir + "/b");
  ExpectSameLadder(scene, flags);
  for (const char* key : {"num_rungs", "base_path_energy", "variation_energy"})
    EXPECT_EQ(scene.at(key), flags.at(key)) << key;
  EXPECT_TRUE(scene.at("converged").get<bool>());
  EXPECT_EQ(scene.at("rungs").size(), 4u);
  ExpectSameFiles(scene.at("files"), flags.at("files"));  // base_00 .. base_04, transported, variation
  EXPECT_EQ(scene.at("files").size(), 7u);
}

TEST(CliScene, ShippedCombineSceneIsTheExample) {
  const std::string dir = testing::TempDir();
  const nlohmann::json scene = testing::RunToolJson("run " + Scene("combine_plate.json") + " --out " + dir + "/a");
  const nlohmann::json flags = testing::RunToolJson("combine --out " + dir + "/b");
  ASSERT_EQ(scene.at("methods").size(), 3u);
  for (const char* m : {"A", "B", "C"}) {
    const nlohmann::json &a = scene.at("methods").at(m), &b = flags.at("methods").at(m);
    ExpectSameLadder(a, b);
    EXPECT_EQ(a.at("energy_from_s"), b.at("energy_from_s")) << m;
    ExpectSameFiles(nlohmann::json::array({a.at("file")}), nlohmann::json::array({b.at("file")}));
  }
  EXPECT_EQ(scene.at("differences"), flags.at("differences"));
  EXPECT_TRUE(scene.at("converged").get<bool>());
}

TEST(CliScene, ShippedHolonomySceneIsTheExample) {
  const std::string dir = testing::TempDir();
  const nlohmann::json scene = testing::RunToolJson("run " + Scene("holonomy_plate.json") + " --out " + dir + "/a");
  const nlohmann::json flags = testing::RunToolJson("holonomy --out " + dir + "/b");
  ExpectSameLadder(scene, flags);
  for (const char* key : {"edge_steps", "holonomy_l2", "variation_l2", "relative_holonomy"})
    EXPECT_EQ(scene.at(key), flags.at(key)) << key;
  EXPECT_TRUE(scene.at("converged").get<bool>());
  ExpectSameFiles(scene.at("files"), flags.at("files"));  // loop_*, returned, variation
}

TEST(CliScene, ShippedTriangleSceneIsTheExample) {
  const std::string dir = testing::TempDir();
  const nlohmann::json scene = testing::RunToolJson("run " + Scene("triangle_plate.json") + " --out " + dir + "/a");
  const nlohmann::json flags = testing::RunToolJson("triangle --out " + dir + "/b");
  for (const char* key : {"edge_lengths", "vertex_distances", "objective", "points", "converged", "material"})
    EXPECT_EQ(scene.at(key), flags.at(key)) << key;
  EXPECT_TRUE(scene.at("converged").get<bool>());
  ExpectSameFiles(scene.at("files"), flags.at("files"));  // edges, spokes, barycenter
}

TEST(CliScene, ShippedModesSceneIsTheExample) {
  const std::string dir = testing::TempDir();
  const nlohmann::json scene = testing::RunToolJson("run " + Scene("modes_hexagon.json") + " --out " + dir + "/a");
  const nlohmann::json flags = testing::RunToolJson("modes --out " + dir + "/b");
  for (const char* key : {"rigid_eigenvalues", "shift", "vertices", "material"})
    EXPECT_EQ(scene.at(key), flags.at(key)) << key;
  ASSERT_EQ(scene.at("modes").size(), 6u);
  for (size_t i = 0; i < 6; ++i)
    EXPECT_EQ(scene.at("modes")[i].at("eigenvalue"), flags.at("modes")[i].at("eigenvalue")) << i;
  for (const char* key : {"mode", "amplitude", "steps_K", "step_energies", "expected_step_energy", "converged"})
    EXPECT_EQ(scene.at("shot").at(key), flags.at("shot").at(key)) << key;
  EXPECT_EQ(scene.at("shot").at("mode").get<int>(), 1);
  ExpectSameFiles(scene.at("files"), flags.at("files"));                              // mode_*
  ExpectSameFiles(scene.at("shot").at("files"), flags.at("shot").at("files"));        // shot_*
}

TEST(CliScene, ReducedModelMatchesTheFullModelWithFewerBlocks) {
  const std::string ab = testing::DataPath("hexagon.obj") + " " + testing::DataPath("hexagon_bump.obj");
  for (const std::string solver : {"newton", "ceres"}) {
    // Tight tolerances (Ceres' Gauss-Newton steps stall near 1e-9 of the blend's EL).
    const std::string tolerance = solver == "newton" ? "1e-12" : "1e-8";
    const std::string args =
        "interpolate " + ab + " --steps 2 --free-ring 165 4 --tolerance " + tolerance + " --solver " + solver;
    const nlohmann::json reduced = testing::RunToolJson(args);
    const nlohmann::json full = testing::RunToolJson(args + " --full-model");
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
  const nlohmann::json both = testing::RunToolJson("energy " + testing::DataPath("plate.obj") + " " + testing::DataPath("plate_rolled.obj"));
  const nlohmann::json bending = testing::RunToolJson("run " + dir + "/bending.json");
  const nlohmann::json membrane = testing::RunToolJson("run " + dir + "/membrane.json");
  EXPECT_EQ(bending.at("model").at("modelled").at("membrane_blocks").get<int>(), 0);
  EXPECT_EQ(bending.at("model").at("modelled").at("bending_blocks").get<int>(), 1160);  // interior edges of the plate
  EXPECT_EQ(bending.at("membrane").get<double>(), 0.0);
  EXPECT_EQ(bending.at("bending"), both.at("bending"));
  EXPECT_EQ(membrane.at("model").at("modelled").at("bending_blocks").get<int>(), 0);
  EXPECT_EQ(membrane.at("bending").get<double>(), 0.0);
  EXPECT_EQ(membrane.at("membrane"), both.at("membrane"));
  // Interpolation with the membrane only: no bending block in the model.
  const nlohmann::json path = testing::RunToolJson("interpolate " + testing::DataPath("hexagon.obj") + " " +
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
  const nlohmann::json direct = testing::RunToolJson(args + " --save-scene " + dir + "/saved.json");
  const nlohmann::json saved = nlohmann::json::parse(testing::ReadFile(dir + "/saved.json"));
  EXPECT_EQ(saved.at("task"), "interpolate");
  EXPECT_EQ(saved.at("material").at("thickness").get<double>(), 0.1);
  EXPECT_EQ(saved.at("solver").at("linear_solver"), "cholesky");
  EXPECT_EQ(saved.at("free").at("rings")[0].at("n").get<int>(), 4);
  ExpectSameInterpolation(direct, testing::RunToolJson("run " + dir + "/saved.json"));
  // The same for extrapolation and energy.
  const nlohmann::json shot = testing::RunToolJson("extrapolate --steps 2 --reuse-factorization --save-scene " + dir + "/shot.json");
  const nlohmann::json rerun = testing::RunToolJson("run " + dir + "/shot.json");
  EXPECT_EQ(shot.at("steps")[1].at("membrane"), rerun.at("steps")[1].at("membrane"));
  EXPECT_EQ(nlohmann::json::parse(testing::ReadFile(dir + "/shot.json")).at("first_step").get<double>(), 0.1);
  const std::string e = "energy " + testing::DataPath("plate.obj") + " " + testing::DataPath("plate_bent.obj") + " --mu 2";
  const nlohmann::json energy = testing::RunToolJson(e + " --save-scene " + dir + "/e.json");  // first: writes e.json
  EXPECT_EQ(energy.at("total"), testing::RunToolJson("run " + dir + "/e.json").at("total"));
}

TEST(CliScene, SaveSceneRoundTripsForTransportAndModes) {
  const std::string dir = testing::TempDir();
  const std::string hex = testing::DataPath("hexagon.obj"), bump = testing::DataPath("hexagon_bump.obj");
  // The bump carried along its own geodesic, the boundary fixed (FixedSettings).
  const nlohmann::json direct =
      testing::RunToolJson("transport " + hex + " " + bump + " " + bump + " --rungs 1 --steps 2 --epsilon 0.5 --solver ceres " +
              "--fixed-boundary --out " + dir + "/a --save-scene " + dir + "/t.json");
  const nlohmann::json saved = nlohmann::json::parse(testing::ReadFile(dir + "/t.json"));
  EXPECT_EQ(saved.at("task"), "transport");
  EXPECT_EQ(saved.at("shapes")[2], bump);
  EXPECT_EQ(saved.at("rungs").get<int>(), 1);
  EXPECT_EQ(saved.at("steps").get<int>(), 2);
  EXPECT_EQ(saved.at("epsilon").get<double>(), 0.5);
  EXPECT_EQ(saved.at("solver").at("method"), "ceres");
  EXPECT_TRUE(saved.at("fixed").at("boundary").get<bool>());
  EXPECT_EQ(direct.at("fixed_vertices").get<int>(), 60);  // the boundary of the 10-ring hexagon: 6 x 10
  const nlohmann::json rerun = testing::RunToolJson("run " + dir + "/t.json --out " + dir + "/b");
  ExpectSameLadder(direct, rerun);
  EXPECT_EQ(direct.at("base_path_energy"), rerun.at("base_path_energy"));
  ExpectSameFiles(direct.at("files"), rerun.at("files"));
  // modes: the nested shot section.
  const nlohmann::json modes = testing::RunToolJson("modes " + bump + " --modes 3 --shoot 2 --shoot-steps 2 --amplitude 0.05 " +
                                       "--plain --save-scene " + dir + "/m.json");
  const nlohmann::json saved_modes = nlohmann::json::parse(testing::ReadFile(dir + "/m.json"));
  EXPECT_EQ(saved_modes.at("shoot").at("mode").get<int>(), 2);
  EXPECT_TRUE(saved_modes.at("plain").get<bool>());
  const nlohmann::json modes_rerun = testing::RunToolJson("run " + dir + "/m.json");
  EXPECT_EQ(modes.at("modes"), modes_rerun.at("modes"));
  EXPECT_EQ(modes.at("shot").at("step_energies"), modes_rerun.at("shot").at("step_energies"));
}

TEST(CliScene, MalformedScenesFailWithOneLineAndWriteNothing) {
  const std::string dir = testing::TempDir();
  const std::string plate = testing::DataPath("plate.obj"), bent = testing::DataPath("plate_bent.obj");
  const std::string shapes = R"("shapes": [")" + plate + R"(", ")" + bent + R"("])";
  const std::string hex = testing::DataPath("hexagon.obj"), bump = testing::DataPath("hexagon_bump.obj");
  // A ladder scene of `task` with its `count` shapes: the hexagon, then the bump.
  auto ladder = [&](const std::string& task, int count, const std::string& rest) {
    std::string list = "\"" + hex + "\"";
    for (int i = 1; i < count; ++i) list += ", \"" + bump + "\"";
    return R"({"task": ")" + task + R"(", "shapes": [)" + list + "], " + rest + "}";
  };
  auto transport = [&](const std::string& rest) { return ladder("transport", 3, rest); };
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
      {R"({"task": "interpolate", "shapes": ["nonexistent.obj", ")" + bent + R"("]})", "nonexistent.obj: file does not exist"},
      {R"({"task": "interpolate", "shapes": [")" + plate + R"(", ")" + testing::DataPath("hexagon.obj") + R"("]})",
       "hexagon.obj"},  // another connectivity
      {R"({"task": "transmogrify", )" + shapes + "}", "task: 'transmogrify' is not one of"},
      {R"({)" + shapes + "}", "task: missing"},
      {R"({"task": "energy", "steps": 3, )" + shapes + "}", "steps: unknown key"},
      {R"([1, 2])", "a scene is a JSON object"},
      {transport(R"("rungz": 2)"), "rungz: unknown key"},
      {transport(R"("steps": 3)"), "steps: must be even"},
      {transport(R"("epsilon": 1.5)"), "epsilon: must be > 0 and <= 1"},
      {transport(R"("solver": {"warmstart": false})"), "solver.warmstart: unknown key"},
      {transport(R"("fixed": {"indices": [331]})"), "fixed.indices: vertex 331 out of range"},
      {transport(R"("free": {"indices": []})"), "empty free set"},
      {R"({"task": "transport", "shapes": [")" + hex + R"(", ")" + hex + R"("]})", "shapes: expected 3 mesh files"},
      {ladder("holonomy", 4, R"("fraction": 0)"), "fraction: must be > 0"},
      {ladder("combine", 3, R"("method": "D")"), "method: 'D' is not one of"},
      {R"({"task": "modes", "shapes": [")" + hex + R"("], "shoot": {"mode": 6}})", "shoot.mode: must be in [-1, 5]"},
      {R"({"task": "modes", "shapes": [")" + hex + R"("], "fixed": {"boundary": true}})", "fixed: unknown key"},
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

// The gallery's scenes (data/scenes/paper/, docs/paper.md) are valid and name files
// that exist; the faces of Fig. 1 are third-party (../shared/data/faces), so that
// scene is checked only where they are present.
TEST(CliScene, PaperScenesPassTheCheck) {
  std::vector<std::string> scenes;
  for (const auto& entry : std::filesystem::directory_iterator(Scene("paper")))
    if (entry.path().extension() == ".json") scenes.push_back(entry.path().string());
  std::sort(scenes.begin(), scenes.end());
  ASSERT_GE(scenes.size(), 10u);
  const bool faces = !testing::SharedDataPath("faces/neutral.ply").empty();
  for (const std::string& scene : scenes) {
    const bool needs_faces = testing::ReadFile(scene).find("shared/data/faces") != std::string::npos;
    if (needs_faces && !faces) continue;
    const ToolRun run = RunTool("run " + scene + " --check");
    EXPECT_EQ(run.exit_code, 0) << scene << ": " << run.err;
  }
  if (!faces) GTEST_SKIP() << "../shared/data/faces is absent: the scenes that need the faces were not checked";
}

}  // namespace
}  // namespace shellspace
