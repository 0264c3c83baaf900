// Local dissipation (shellspace/dissipation.h) against independent formulas, and
// `shellspace render` end to end: side files whose per-face values add up to the
// summary's step energies, PNGs of the expected size that are not blank.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "shellspace/dissipation.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/path_statistics.h"
#include "shellspace/reference.h"
#include "shellspace/shape.h"
#include "test_util.h"

namespace shellspace {
namespace {

double RelativeDifference(double a, double b) { return std::abs(a - b) / std::max(std::abs(b), 1e-300); }

Eigen::Vector3d Row(const Positions& p, int v) { return p.row(v).transpose(); }

// A deformation of the plate with clearly non-zero membrane and bending parts.
struct Step {
  Shape plate;
  Positions deformed;
  Material material{1.0, 1.0, 0.01};
};
Step BentAndStretched() {
  Step s;
  s.plate = LoadShape(testing::DataPath("plate.obj"));
  const Positions bent = LoadCompatiblePositions(testing::DataPath("plate_bent.obj"), s.plate.topology);
  std::mt19937 rng(7);
  s.deformed = testing::Perturb(1.1 * bent, 0.01, &rng);
  return s;
}

TEST(Dissipation, FaceSumsEqualTheStepEnergy) {
  const Step s = BentAndStretched();
  const LocalDissipation local = FaceDissipation(s.plate.topology, s.plate.positions, s.deformed, s.material);
  const EnergySplit energy = ElasticEnergy(s.plate.topology, s.plate.positions, s.deformed, s.material);
  ASSERT_GT(energy.membrane, 1e-3);
  ASSERT_GT(energy.bending, 1e-4);
  const EnergySplit sum = local.Sum();
  EXPECT_LT(RelativeDifference(sum.membrane, energy.membrane), 1e-12);
  EXPECT_LT(RelativeDifference(sum.bending, energy.bending), 1e-12);
  EXPECT_LT(RelativeDifference(sum.total, energy.total), 1e-12);
  for (int f = 0; f < s.plate.topology.num_faces(); ++f) {
    EXPECT_GE(local.membrane[f], 0.0);
    EXPECT_GE(local.bending[f], 0.0);
    EXPECT_DOUBLE_EQ(local.total[f], local.membrane[f] + local.bending[f]);
  }
}

// Each face's terms against the hand-written reference (reference.h): the membrane
// term of that triangle, and half the hinge term of each of its interior edges.
TEST(Dissipation, FaceTermsMatchTheReferenceFormulas) {
  const Step s = BentAndStretched();
  const Topology& t = s.plate.topology;
  const LocalDissipation local = FaceDissipation(t, s.plate.positions, s.deformed, s.material);
  std::vector<double> bending(t.num_faces(), 0.0);
  for (const Hinge& h : t.hinges) {
    const Eigen::Vector3d x[4] = {Row(s.plate.positions, h.i), Row(s.plate.positions, h.j),
                                  Row(s.plate.positions, h.k), Row(s.plate.positions, h.l)};
    const Eigen::Vector3d y[4] = {Row(s.deformed, h.i), Row(s.deformed, h.j), Row(s.deformed, h.k),
                                  Row(s.deformed, h.l)};
    const double w = s.material.bending_weight * reference::HingeBending(x, y, reference::ElementOrder::kValue).energy;
    bending[h.face0] += 0.5 * w;
    bending[h.face1] += 0.5 * w;
  }
  for (int f = 0; f < t.num_faces(); ++f) {
    Eigen::Vector3d x[3], y[3];
    for (int c = 0; c < 3; ++c) {
      x[c] = Row(s.plate.positions, t.faces(f, c));
      y[c] = Row(s.deformed, t.faces(f, c));
    }
    const double membrane =
        reference::MembraneTriangle(x, y, s.material.mu, s.material.lambda, reference::ElementOrder::kValue).energy;
    EXPECT_LT(RelativeDifference(local.membrane[f], membrane), 1e-9) << "face " << f;
    EXPECT_NEAR(local.bending[f], bending[f], 1e-9 * std::max(bending[f], 1e-12)) << "face " << f;
    EXPECT_NEAR(local.area[f], 0.5 * (x[1] - x[0]).cross(x[2] - x[0]).norm(), 1e-15) << "face " << f;
  }
}

TEST(Dissipation, ZeroForARigidMotion) {
  const Shape plate = LoadShape(testing::DataPath("plate_bent.obj"));
  std::mt19937 rng(3);
  const Positions moved = testing::RandomRigidMotion(plate.positions, &rng);
  const LocalDissipation local = FaceDissipation(plate.topology, plate.positions, moved, Material{1.0, 1.0, 0.01});
  EXPECT_LT(local.membrane.cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT(local.bending.cwiseAbs().maxCoeff(), 1e-12);
}

TEST(Dissipation, VertexVariantKeepsSumsAndAveragesDensities) {
  const Step s = BentAndStretched();
  const Topology& t = s.plate.topology;
  const LocalDissipation faces = FaceDissipation(t, s.plate.positions, s.deformed, s.material);
  const LocalDissipation vertices = VertexDissipation(t, faces);
  ASSERT_EQ(vertices.total.size(), t.num_vertices);
  EXPECT_LT(RelativeDifference(vertices.Sum().total, faces.Sum().total), 1e-12);
  EXPECT_LT(RelativeDifference(vertices.area.sum(), faces.area.sum()), 1e-12);
  // Vertex density = area-weighted average of the densities of its faces.
  std::vector<double> weighted(t.num_vertices, 0.0), area(t.num_vertices, 0.0);
  const Eigen::VectorXd face_density = faces.Density();
  for (int f = 0; f < t.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      weighted[t.faces(f, c)] += faces.area[f] * face_density[f];
      area[t.faces(f, c)] += faces.area[f];
    }
  }
  const Eigen::VectorXd density = vertices.Density();
  for (int v = 0; v < t.num_vertices; ++v) EXPECT_LT(RelativeDifference(density[v], weighted[v] / area[v]), 1e-12);
}

TEST(Dissipation, RejectsMismatchedShapes) {
  const Shape plate = LoadShape(testing::DataPath("plate.obj"));
  const Positions fewer = plate.positions.topRows(plate.positions.rows() - 1);
  EXPECT_THROW(FaceDissipation(plate.topology, plate.positions, fewer, Material()), Error);
}

// ------------------------------------------------- deviation from linear blending

// A path whose inner shape is the first scaled by 1.1 between equal ends: every edge
// is 10 % longer than the blend, every angle unchanged (scaling keeps angles).
TEST(LinearDeviation, ScaledInnerShape) {
  const Shape bent = LoadShape(testing::DataPath("plate_bent.obj"));
  const LinearDeviation d = PathLinearDeviation(bent.topology, {bent.positions, 1.1 * bent.positions, bent.positions});
  EXPECT_NEAR(d.max_length, 0.1, 1e-12);
  EXPECT_NEAR(d.max_length_without_worst, 0.1, 1e-12);
  EXPECT_LT(d.max_angle, 1e-9);
  EXPECT_EQ(d.edges, static_cast<int>(bent.topology.edges.size()));
  EXPECT_EQ(d.hinges, static_cast<int>(bent.topology.hinges.size()));
  EXPECT_EQ(d.inner_shapes, 1);
}

// Lengths that change linearly in t (a uniform scaling 1 + t) and constant angles
// are no deviation; one moved vertex deviates only on its few edges, which omitting
// the worst 1 % removes.
TEST(LinearDeviation, LinearScalingIsNoneAndOutliersAreOmitted) {
  const Shape bent = LoadShape(testing::DataPath("plate_bent.obj"));
  Path path;
  for (int k = 0; k <= 4; ++k) path.push_back((1.0 + k / 4.0) * bent.positions);
  const LinearDeviation none = PathLinearDeviation(bent.topology, path);
  EXPECT_LT(none.max_length, 1e-12);
  EXPECT_LT(none.max_angle, 1e-9);
  path[2].row(220) += Eigen::RowVector3d(0.0, 0.0, 0.05);  // an interior vertex: 6 edges
  const LinearDeviation one = PathLinearDeviation(bent.topology, path, 0.01);
  EXPECT_GT(one.max_length, 1e-3);
  EXPECT_GT(one.max_angle, 1e-2);
  EXPECT_LT(one.max_length_without_worst, 1e-12);  // 1 % of 1240 edges: 12 omitted
  EXPECT_GT(PathLinearDeviation(bent.topology, path, 0.0).max_length_without_worst, 1e-3);
  EXPECT_THROW(PathLinearDeviation(bent.topology, {path[0], path[1]}), Error);
  EXPECT_THROW(PathLinearDeviation(bent.topology, path, 1.0), Error);
}

// ---------------------------------------------------------------- the command

// Pixel statistics of a PNG (tests/browser/image_stats.py, Debian's python3-pil).
nlohmann::json ImageStats(const std::string& png) {
  const testing::ToolRun run = testing::RunProgram("/usr/bin/python3", std::string(SHELLSPACE_IMAGE_STATS) + " " + png);
  EXPECT_EQ(run.exit_code, 0) << run.err;
  return run.exit_code == 0 ? nlohmann::json::parse(run.out) : nlohmann::json::object();
}

// Sums of dissipation.csv per step: {step: {membrane, bending, total}}; also checks
// the header and that every step lists every face once.
std::map<int, EnergySplit> CsvStepSums(const std::string& path, int num_faces) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "step,face,area,membrane,bending,total");
  std::map<int, EnergySplit> sums;
  std::map<int, int> rows;
  while (std::getline(in, line)) {
    int step = 0, face = 0;
    double area = 0, membrane = 0, bending = 0, total = 0;
    EXPECT_EQ(std::sscanf(line.c_str(), "%d,%d,%lf,%lf,%lf,%lf", &step, &face, &area, &membrane, &bending, &total), 6)
        << line;
    EXPECT_EQ(face, rows[step]++);
    EXPECT_GT(area, 0.0);
    sums[step].membrane += membrane;
    sums[step].bending += bending;
    sums[step].total += total;
  }
  for (const auto& [step, count] : rows) EXPECT_EQ(count, num_faces) << "step " << step;
  return sums;
}

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(testing::ReadFile(path)); }

void ExpectSplitNear(const EnergySplit& a, const nlohmann::json& b, const std::string& what) {
  for (const auto& [value, key] : {std::pair{a.membrane, "membrane"}, {a.bending, "bending"}, {a.total, "total"}}) {
    const double expected = b.at(key).get<double>();
    EXPECT_LT(std::abs(value - expected), 1e-10 * std::max(std::abs(b.at("total").get<double>()), 1e-300))
        << what << " " << key << ": " << value << " vs " << expected;
  }
}

// Solves with `solve_args` into a fresh folder, renders it and checks the pictures:
// the strip is --width wide and taller than a title row, the plot 1000 x 500;
// neither is blank (many colours, a good share of non-background pixels). Returns
// the summary, dissipation.json and the CSV's step sums.
struct RenderedFolder {
  nlohmann::json summary, data;
  std::map<int, EnergySplit> sums;
};
RenderedFolder SolveAndRender(const std::string& solve_args) {
  const std::string dir = testing::TempDir() + "/out";
  const testing::ToolRun solve = testing::RunTool(solve_args + " --quiet --out " + dir);
  EXPECT_EQ(solve.exit_code, 0) << solve.err;
  const testing::ToolRun run = testing::RunTool("render " + dir + " --width 900");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  for (const char* name : {"strip.png", "dissipation.png", "view.html", "dissipation.csv", "dissipation.json"})
    EXPECT_TRUE(std::filesystem::exists(dir + "/" + name)) << name;
  const nlohmann::json strip = ImageStats(dir + "/strip.png");
  EXPECT_EQ(strip.value("width", 0), 900);
  EXPECT_GT(strip.value("height", 0), 150);
  EXPECT_LT(strip.value("height", 0), 900 * 3);
  EXPECT_GT(strip.value("colours", 0), 200);
  EXPECT_GT(strip.value("non_background", 0.0), 0.05);
  const nlohmann::json plot = ImageStats(dir + "/dissipation.png");
  EXPECT_EQ(plot.value("width", 0), 1000);
  EXPECT_EQ(plot.value("height", 0), 500);
  EXPECT_GT(plot.value("colours", 0), 10);
  EXPECT_GT(plot.value("non_background", 0.0), 0.03);
  // No scratch files left behind.
  for (const auto& entry : std::filesystem::directory_iterator(dir))
    EXPECT_EQ(entry.path().filename().string().find(".render_"), std::string::npos) << entry.path();
  RenderedFolder out;
  out.summary = ReadJson(dir + "/summary.json");
  out.data = ReadJson(dir + "/dissipation.json");
  out.sums = CsvStepSums(dir + "/dissipation.csv", out.summary.at("faces").get<int>());
  return out;
}

TEST(RenderCommand, InterpolationFolder) {
  const RenderedFolder r = SolveAndRender("interpolate --steps 3");
  EXPECT_EQ(r.data.at("kind"), "interpolation");
  EXPECT_DOUBLE_EQ(r.data.at("scale").get<double>(), 9.0);
  ASSERT_EQ(r.sums.size(), 3u);
  for (int k = 1; k <= 3; ++k) {
    // The summary's dissipation rate K^2 W of step k, and the plotted step sums.
    ExpectSplitNear(r.sums.at(k), r.summary.at("steps").at(k - 1), "csv vs summary, step " + std::to_string(k));
    ExpectSplitNear(r.sums.at(k), r.data.at("steps").at(k - 1), "csv vs dissipation.json, step " + std::to_string(k));
  }
  EXPECT_LT(r.data.at("summary_max_relative_difference").get<double>(), 1e-10);
  // The Fig. 4 statistic of the geodesic: present, and a fraction for lengths.
  const nlohmann::json& deviation = r.data.at("linear_deviation");
  EXPECT_GT(deviation.at("max_length_relative").get<double>(), 0.0);
  EXPECT_LE(deviation.at("max_length_relative_without_worst").get<double>(),
            deviation.at("max_length_relative").get<double>());
  EXPECT_LE(deviation.at("max_angle_degrees_without_worst").get<double>(),
            deviation.at("max_angle_degrees").get<double>());
}

TEST(RenderCommand, ExtrapolationFolder) {
  const RenderedFolder r = SolveAndRender("extrapolate --steps 3");
  EXPECT_EQ(r.data.at("kind"), "extrapolation");
  ASSERT_EQ(r.sums.size(), 4u);  // s_0 .. s_4
  ExpectSplitNear(r.sums.at(1), r.summary.at("initial"), "csv vs summary, step 1");
  for (const auto& step : r.summary.at("steps")) {
    const int k = step.at("shape").get<int>();
    ExpectSplitNear(r.sums.at(k), step, "csv vs summary, step " + std::to_string(k));
    ExpectSplitNear(r.sums.at(k), r.data.at("steps").at(k - 1), "csv vs dissipation.json, step " + std::to_string(k));
  }
}

TEST(RenderCommand, DensityAndQuantityOptions) {
  const std::string dir = testing::TempDir() + "/interp";
  ASSERT_EQ(testing::RunTool("interpolate --steps 2 --quiet --out " + dir).exit_code, 0);
  const testing::ToolRun run =
      testing::RunTool("render " + dir + " --quantity bending --density --no-html --strip " + dir + "/b.png");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_TRUE(std::filesystem::exists(dir + "/b.png"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/view.html"));
  EXPECT_GT(ImageStats(dir + "/b.png").value("colours", 0), 100);
}

TEST(RenderCommand, ClearErrors) {
  const std::string tmp = testing::TempDir();
  auto expect_error = [](const std::string& args, const std::string& needle) {
    const testing::ToolRun r = testing::RunTool(args);
    EXPECT_EQ(r.exit_code, 1) << args << ": " << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << args << ": " << r.err;
  };
  expect_error("render " + tmp + "/missing", "no such folder");
  expect_error("render " + tmp, "summary.json: missing");
  const std::string dir = tmp + "/out";
  ASSERT_EQ(testing::RunTool("interpolate --steps 2 --quiet --out " + dir).exit_code, 0);
  // Python that cannot run, and a shape swapped for a mesh of another connectivity.
  const testing::ToolRun no_python =
      testing::RunProgram("env", "SHELLSPACE_PYTHON=" + tmp + "/no-python " + SHELLSPACE_TOOL + " render " + dir);
  EXPECT_EQ(no_python.exit_code, 1);
  EXPECT_NE(no_python.err.find("SHELLSPACE_PYTHON"), std::string::npos) << no_python.err;
  std::filesystem::copy_file(testing::DataPath("hexagon.obj"), dir + "/shape_01.obj",
                             std::filesystem::copy_options::overwrite_existing);
  expect_error("render " + dir, "shape_01.obj");
}

// ------------------------------------------------------- the operations' folders

// Runs a built-in example scene into a fresh folder and renders it: render.json lists
// the panels and the checks, every check agrees with the summary (whose value the test
// reads itself), the pictures have their sizes and are not blank.
struct RenderedOperation {
  nlohmann::json summary, data;
  std::string dir;
};
RenderedOperation RunAndRender(const std::string& scene, const std::string& kind, int plot_width = 1000) {
  RenderedOperation r;
  r.dir = testing::TempDir() + "/" + kind;
  const testing::ToolRun solve = testing::RunTool("run " + testing::DataPath("scenes/" + scene) + " --quiet --out " + r.dir);
  EXPECT_EQ(solve.exit_code, 0) << solve.err;
  const testing::ToolRun run = testing::RunTool("render " + r.dir + " --width 800");
  EXPECT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(run.err.find("warning"), std::string::npos) << run.err;
  r.summary = ReadJson(r.dir + "/summary.json");
  r.data = ReadJson(r.dir + "/render.json");
  EXPECT_EQ(r.data.at("kind"), kind);
  EXPECT_FALSE(r.data.at("checks").empty());
  for (const auto& c : r.data.at("checks")) {
    EXPECT_LT(c.at("relative_difference").get<double>(), 1e-9) << c.dump();
    EXPECT_EQ(c.at("relative_difference").get<double>(),
              std::abs(c.at("computed").get<double>() - c.at("summary").get<double>()) /
                  std::max(std::abs(c.at("summary").get<double>()), 1e-300));
  }
  const int faces = r.data.at("faces").get<int>();
  for (const auto& p : r.data.at("panels")) {
    EXPECT_TRUE(std::filesystem::exists(r.dir + "/" + p.at("shape").get<std::string>())) << p.dump();
    if (!p.at("values").is_null()) EXPECT_EQ(p.at("values").size(), size_t(faces)) << p.at("title");
  }
  const nlohmann::json strip = ImageStats(r.dir + "/strip.png");
  EXPECT_EQ(strip.value("width", 0), 800);
  EXPECT_GT(strip.value("colours", 0), 200);
  EXPECT_GT(strip.value("non_background", 0.0), 0.05);
  const nlohmann::json plot = ImageStats(r.dir + "/plot.png");
  EXPECT_EQ(plot.value("width", 0), plot_width);
  EXPECT_EQ(plot.value("height", 0), 500);
  EXPECT_GT(plot.value("non_background", 0.0), 0.02);
  return r;
}

// The computed value of a check, by name (fails the test if absent).
double Checked(const nlohmann::json& data, const std::string& name) {
  for (const auto& c : data.at("checks"))
    if (c.at("name") == name) return c.at("computed").get<double>();
  ADD_FAILURE() << "no check " << name;
  return NAN;
}

TEST(RenderOperation, Transport) {
  const RenderedOperation r = RunAndRender("transport_plate.json", "transport");
  for (const char* which : {"variation_energy", "transported_energy"})
    for (const char* part : {"membrane", "bending", "total"})
      EXPECT_NEAR(Checked(r.data, std::string(which) + "." + part), r.summary.at(which).at(part).get<double>(),
                  1e-12 * r.summary.at(which).at("total").get<double>());
  // The base path (5 shapes), the variation and the transported variation, coloured.
  EXPECT_EQ(r.data.at("panels").size(), 7u);
  EXPECT_TRUE(r.data.at("panels").back().at("values").is_array());
}

TEST(RenderOperation, Combine) {
  const RenderedOperation r = RunAndRender("combine_plate.json", "combine");
  for (const char* pair : {"AB", "AC", "BC"}) {
    const double reported = r.summary.at("differences").at(pair).get<double>();
    EXPECT_NEAR(Checked(r.data, std::string("differences.") + pair), reported, 1e-9 * reported);
  }
  // A difference panel's largest face value is at most the largest vertex distance.
  const nlohmann::json& panel = r.data.at("panels").at(3);
  EXPECT_EQ(panel.at("title"), "A - B");
  double largest = 0.0;
  for (const auto& v : panel.at("values")) largest = std::max(largest, v.get<double>());
  EXPECT_GT(largest, 0.3 * r.summary.at("differences").at("AB").get<double>());
  EXPECT_LE(largest, r.summary.at("differences").at("AB").get<double>() * (1 + 1e-12));
}

TEST(RenderOperation, Holonomy) {
  const RenderedOperation r = RunAndRender("holonomy_plate.json", "holonomy");
  EXPECT_NEAR(Checked(r.data, "holonomy_l2"), r.summary.at("holonomy_l2").get<double>(),
              1e-9 * r.summary.at("holonomy_l2").get<double>());
  // The bump 0.05 sin(pi x) sin(pi y) on the unit square: L2 norm 0.05 / 2.
  EXPECT_NEAR(Checked(r.data, "variation_l2"), 0.025, 1e-3);
  EXPECT_TRUE(std::filesystem::exists(r.dir + "/variation.obj"));
}

TEST(RenderOperation, Triangle) {
  const RenderedOperation r = RunAndRender("triangle_plate.json", "triangle");
  for (int e = 0; e < 3; ++e) {
    EXPECT_NEAR(Checked(r.data, "edge_lengths[" + std::to_string(e) + "]"),
                r.summary.at("edge_lengths").at(e).get<double>(), 1e-12);
    EXPECT_NEAR(Checked(r.data, "vertex_distances[" + std::to_string(e) + "]"),
                r.summary.at("vertex_distances").at(e).get<double>(), 1e-12);
  }
  EXPECT_EQ(r.data.at("plot").at("points"), r.summary.at("points"));
  // 3 edges of 5 shapes, the barycenter and the middle of each spoke.
  EXPECT_EQ(r.data.at("panels").size(), 19u);
}

TEST(RenderOperation, Modes) {
  const RenderedOperation r = RunAndRender("modes_hexagon.json", "modes", 2000);
  const nlohmann::json& steps = r.summary.at("shot").at("step_energies");
  ASSERT_EQ(r.data.at("plot").at("steps").size(), steps.size());
  for (size_t k = 0; k < steps.size(); ++k)
    EXPECT_NEAR(Checked(r.data, "shot.step_energies[" + std::to_string(k) + "].total"),
                steps.at(k).at("total").get<double>(), 1e-9 * steps.at(k).at("total").get<double>());
  // Each mode file is the shape displaced by at most a tenth of its bounding box diagonal.
  const Shape shape = LoadShape(r.dir + "/shape.obj");
  const double size = (shape.positions.colwise().maxCoeff() - shape.positions.colwise().minCoeff()).norm();
  const Positions mode = LoadCompatiblePositions(r.dir + "/mode_00.obj", shape.topology);
  EXPECT_NEAR((mode - shape.positions).rowwise().norm().maxCoeff(), 0.1 * size, 1e-9 * size);
}

// The view from a scene's "render" section; bad values are errors naming the key.
TEST(RenderOperation, SceneView) {
  const std::string tmp = testing::TempDir();
  const std::string scene = tmp + "/s.json";
  {
    std::ofstream f(scene);
    f << R"({"task": "holonomy", "shapes": [")" << testing::DataPath("plate.obj") << R"(", ")"
      << testing::DataPath("plate_bent.obj") << R"(", ")" << testing::DataPath("plate_rolled.obj") << R"(", ")"
      << testing::DataPath("plate_bump.obj") << R"("], "fraction": 0.25, "output": {"dir": "out"},
        "render": {"up": "+z", "azimuth": -30, "elevation": 10}})";
  }
  ASSERT_EQ(testing::RunTool("run " + scene + " --check").exit_code, 0);
  ASSERT_EQ(testing::RunTool("run " + scene + " --quiet").exit_code, 0);
  const testing::ToolRun run = testing::RunTool("render --scene " + scene + " --width 600");
  ASSERT_EQ(run.exit_code, 0) << run.err;
  EXPECT_EQ(ImageStats(tmp + "/out/strip.png").value("width", 0), 600);
  // The view changes the picture: another azimuth, other pixels.
  ASSERT_EQ(testing::RunTool("render --scene " + scene + " --width 600 --azimuth 40 --strip " + tmp + "/b.png")
                .exit_code, 0);
  EXPECT_NE(testing::ReadFile(tmp + "/out/strip.png"), testing::ReadFile(tmp + "/b.png"));
  {
    std::ofstream f(tmp + "/bad.json");
    f << R"({"task": "modes", "shapes": [")" << testing::DataPath("hexagon.obj") << R"("], "render": {"azimut": 3}})";
  }
  const testing::ToolRun bad = testing::RunTool("run " + tmp + "/bad.json --check");
  EXPECT_EQ(bad.exit_code, 1);
  EXPECT_NE(bad.err.find("render.azimut: unknown key"), std::string::npos) << bad.err;
  const testing::ToolRun none = testing::RunTool("render");
  EXPECT_EQ(none.exit_code, 1);
  EXPECT_NE(none.err.find("give DIR or --scene"), std::string::npos) << none.err;
}

}  // namespace
}  // namespace shellspace
