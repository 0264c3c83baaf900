// `shellspace distances` and the inputs every collection command shares (--list FILE,
// commands/commands.h CollectionInputs): the CSV matrices against the summary, both
// directions, the scene task, and one-line errors for bad lists that write nothing.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"
#include "test_util.h"

namespace shellspace {
namespace {

using testing::RunTool;
using testing::ToolRun;

std::string Collection(const std::string& name) { return testing::DataPath("collection/" + name); }

// The rows of a CSV file of numbers.
std::vector<std::vector<double>> ReadCsv(const std::string& path) {
  std::vector<std::vector<double>> rows;
  std::istringstream lines(testing::ReadFile(path));
  for (std::string line; std::getline(lines, line);) {
    rows.emplace_back();
    std::istringstream cells(line);
    for (std::string cell; std::getline(cells, cell, ',');) rows.back().push_back(std::strtod(cell.c_str(), nullptr));
  }
  return rows;
}

// A list in a fresh folder naming meshes of data/collection by relative paths, with a
// comment, blank lines and white space around a name.
std::string WriteList(const std::string& dir, const std::vector<std::string>& lines) {
  const std::string list = dir + "/lists/shapes.txt";
  std::filesystem::create_directories(dir + "/lists");
  std::ofstream out(list);
  for (const std::string& line : lines) out << line << "\n";
  return list;
}

std::string RelativeToLists(const std::string& dir, const std::string& name) {
  return std::filesystem::relative(Collection(name), dir + "/lists").string();
}

TEST(CliDistances, WritesTheMatricesAsCsvAndTheSummary) {
  const std::string dir = testing::TempDir();
  const std::string list = WriteList(dir, {"# two of the plates, then a third", "", "  " + RelativeToLists(dir, "bent_x.obj") + "  ",
                                           RelativeToLists(dir, "twisted.obj"), "   # indented comment", ""});
  const std::string out = dir + "/out";
  const nlohmann::json summary =
      testing::RunToolJson("distances " + Collection("flat.obj") + " --list " + list + " --steps 2 --out " + out);
  ASSERT_FALSE(summary.empty());
  // The positional shape first, then the list's, in order.
  ASSERT_EQ(summary.at("shapes").size(), 3u);
  EXPECT_EQ(summary["shapes"][0], Collection("flat.obj"));
  EXPECT_EQ(summary["shapes"][1], Collection("bent_x.obj"));
  EXPECT_EQ(summary["shapes"][2], Collection("twisted.obj"));
  EXPECT_TRUE(summary.at("converged").get<bool>());
  EXPECT_EQ(summary.at("steps_K"), 2);
  EXPECT_EQ(summary.at("pairs").size(), 3u);
  EXPECT_FALSE(summary.contains("asymmetry"));
  const std::vector<std::vector<double>> energies = ReadCsv(out + "/energies.csv");
  const std::vector<std::vector<double>> distances = ReadCsv(out + "/distances.csv");
  const nlohmann::json written = nlohmann::json::parse(testing::ReadFile(out + "/summary.json"));
  EXPECT_EQ(written, summary);
  ASSERT_EQ(energies.size(), 3u);
  ASSERT_EQ(distances.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    ASSERT_EQ(energies[i].size(), 3u);
    ASSERT_EQ(distances[i].size(), 3u);
    EXPECT_EQ(energies[i][i], 0.0);
    for (int j = 0; j < 3; ++j) {
      // Full precision: the CSV holds the summary's numbers exactly.
      EXPECT_EQ(energies[i][j], summary["energies"][i][j].get<double>());
      EXPECT_EQ(distances[i][j], summary["distances"][i][j].get<double>());
      EXPECT_EQ(distances[i][j], std::sqrt(energies[i][j]));
      EXPECT_EQ(energies[i][j], energies[j][i]);  // one direction per pair
      if (i != j) EXPECT_GT(energies[i][j], 0.0);
    }
  }
  for (const nlohmann::json& pair : summary["pairs"]) {
    EXPECT_LT(pair.at("from").get<int>(), pair.at("to").get<int>());
    EXPECT_EQ(pair.at("energy"), summary["energies"][pair["from"].get<int>()][pair["to"].get<int>()]);
    EXPECT_GT(pair.at("iterations").get<int>(), 0);
    EXPECT_TRUE(pair.at("converged").get<bool>());
    EXPECT_GE(pair.at("seconds").get<double>(), 0.0);
  }
}

TEST(CliDistances, BothDirectionsReportTheAsymmetryAndProgressShowsTheTimeLeft) {
  const std::string out = testing::TempDir() + "/out";
  const ToolRun run = RunTool("distances " + Collection("flat.obj") + " " + Collection("bent_y.obj") + " " +
                              Collection("twisted_back.obj") + " --steps 2 --both-directions --workers 1 --out " + out);
  ASSERT_EQ(run.exit_code, 0) << run.err;
  // One progress line per pair, the time left estimated until the last.
  EXPECT_NE(run.err.find("distances: pair 1/6: 0 -> 1"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("left)"), std::string::npos) << run.err;
  EXPECT_NE(run.err.find("pair 6/6: 2 -> 1"), std::string::npos) << run.err;
  const nlohmann::json summary = nlohmann::json::parse(testing::ReadFile(out + "/summary.json"));
  ASSERT_EQ(summary.at("pairs").size(), 6u);
  const std::vector<std::vector<double>> e = ReadCsv(out + "/energies.csv");
  double largest = 0.0, difference = 0.0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      largest = std::max(largest, e[i][j]);
      difference = std::max(difference, std::abs(e[i][j] - e[j][i]));
      if (i != j) EXPECT_NE(e[i][j], e[j][i]);
    }
  EXPECT_DOUBLE_EQ(summary.at("asymmetry").get<double>(), difference / largest);
  EXPECT_GT(summary["asymmetry"].get<double>(), 0.0);
  EXPECT_EQ(summary.at("pair_asymmetry").size(), 3u);
}

TEST(CliDistances, SceneTaskComputesWhatTheFlagsDo) {
  const std::string dir = testing::TempDir();
  const std::string list = WriteList(dir, {RelativeToLists(dir, "bent_x_down.obj"), RelativeToLists(dir, "bent_xy.obj")});
  const std::string scene = dir + "/lists/distances.json";
  std::ofstream(scene) << nlohmann::json{{"task", "distances"},
                                         {"shapes", {Collection("flat.obj")}},
                                         {"list", "shapes.txt"},  // relative to the scene
                                         {"steps", 2},
                                         {"fixed", {{"boundary", true}}},
                                         {"solver", {{"tolerance", 1e-11}, {"workers", 2}}}}
                              .dump();
  const nlohmann::json from_scene = testing::RunToolJson("run " + scene);
  const nlohmann::json from_flags = testing::RunToolJson("distances " + Collection("flat.obj") + " --list " + list +
                                                         " --steps 2 --fixed-boundary --tolerance 1e-11");
  ASSERT_FALSE(from_scene.empty());
  EXPECT_EQ(from_scene.at("energies"), from_flags.at("energies"));
  EXPECT_EQ(from_scene.at("fixed_vertices"), 64);  // the boundary of the 16 x 16 plate
  EXPECT_EQ(from_scene.at("shapes"), from_flags.at("shapes"));
  EXPECT_EQ(RunTool("run --check " + scene).exit_code, 0);
}

// A run that fails on its inputs prints one error line and creates nothing.
void ExpectOneLineErrorWritingNothing(const std::string& args, const std::string& part) {
  const std::string out = testing::TempDir() + "/out";
  const ToolRun run = RunTool(args + " --steps 2 --out " + out);
  EXPECT_EQ(run.exit_code, 1) << args;
  EXPECT_NE(run.err.find(part), std::string::npos) << run.err;
  EXPECT_EQ(std::count(run.err.begin(), run.err.end(), '\n'), 1) << run.err;
  EXPECT_FALSE(std::filesystem::exists(out)) << args;
}

TEST(CliDistances, BadListsAndTooFewShapesAreOneLineErrorsThatWriteNothing) {
  const std::string dir = testing::TempDir();
  ExpectOneLineErrorWritingNothing("distances --list " + dir + "/absent.txt",
                                   dir + "/absent.txt: cannot read the shape list");
  const std::string list = WriteList(dir, {"# a missing mesh on line 3", RelativeToLists(dir, "flat.obj"), "missing.obj"});
  ExpectOneLineErrorWritingNothing("distances " + Collection("bent_x.obj") + " --list " + list,
                                   list + ":3: " + dir + "/lists/missing.obj: file does not exist");
  ExpectOneLineErrorWritingNothing("distances " + Collection("bent_x.obj"),
                                   "need at least 2 shapes (SHAPE... or --list FILE), got 1");
  ExpectOneLineErrorWritingNothing("distances " + Collection("flat.obj") + " " + testing::DataPath("hexagon.obj"),
                                   "hexagon.obj");
}

TEST(CliDistances, TheShippedCollectionListsItsTenPlates) {
  const ToolRun run = RunTool("distances --list " + Collection("shapes.txt") + " --steps 1 --quiet --json");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  const nlohmann::json summary = nlohmann::json::parse(run.out);
  EXPECT_EQ(summary.at("shapes").size(), 10u);
  EXPECT_EQ(summary.at("vertices"), 289);
  EXPECT_EQ(summary.at("pairs").size(), 45u);
  const ToolRun check = RunTool("run --check " + testing::DataPath("scenes/distances_collection.json"));
  EXPECT_EQ(check.exit_code, 0) << check.err;
  EXPECT_NE(check.out.find("a valid distances scene"), std::string::npos) << check.out;
}

}  // namespace
}  // namespace shellspace
