// shellspace render DIR: pictures of a path written by interpolate, extrapolate or
// spline, or of the folder of an operation (transport, combine, holonomy, triangle,
// modes: see "the operations' folders" below; DIR/render.json, strip.png, plot.png).
//
// Reads DIR/summary.json (material, per-step energies) and the shapes it lists,
// computes the per-face dissipation of every step k, W[s_{k-1}, s_k]
// (shellspace/dissipation.h), writes it as side files and runs the Python renderer
// (scripts/render.py, installed as SHARE/render.py: ShareDir in commands.h;
// matplotlib and an inlined three.js) for
//   DIR/strip.png        the shapes side by side, coloured by local dissipation;
//   DIR/dissipation.png  the per-step dissipation, stacked membrane and bending;
//   DIR/view.html        a self-contained interactive view (slider over the shapes).
// Side files (docs/rendering.md):
//   DIR/dissipation.csv  step,face,area,membrane,bending,total: one row per face of
//                        every step 1..K, energies in the summary's scale (below);
//   DIR/dissipation.json the step sums, the scale and their agreement with the
//                        summary.
// Scale: an interpolation summary reports the dissipation rate K^2 W of each step
// (docs/energies.md), an extrapolation summary W itself; the side files and
// pictures use the same scale as the summary they come from, so the per-face values
// of a step add up to the summary's number for that step.
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands/commands.h"
#include "commands/scene.h"
#include "shellspace/dissipation.h"
#include "shellspace/mesh_io.h"
#include "shellspace/metric.h"
#include "shellspace/path_energy.h"
#include "shellspace/path_statistics.h"
#include "shellspace/transport.h"
#include "shellspace/path_io.h"
#include "io/file_io.h"

namespace shellspace {
namespace cli {
namespace {

namespace fs = std::filesystem;

// Relative disagreement with the summary's step energies above which render warns
// (the shapes were edited, or the summary belongs to another run).
constexpr double kSummaryTolerance = 1e-9;

struct RenderSettings {
  std::string dir;
  std::string strip, plot, html;  // "" = DIR/strip.png, DIR/dissipation.png, DIR/view.html
  bool no_html = false;
  bool data_only = false;
  std::string quantity = "total";
  bool density = false;
  int width = 1600;
  std::string up = "auto";
  std::optional<double> azimuth, elevation;  // unset: the scene's, else the renderer's defaults
  std::string scene;                         // --scene: DIR and the view from a scene file
};

nlohmann::json ReadJsonFile(const std::string& path) {
  std::string text;
  try {
    text = internal::ReadInputFile(path);
  } catch (const Error& e) {
    throw Error(path + ": cannot be read (" + internal::ReasonOf(e, path) + ")");
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
}

double Number(const nlohmann::json& object, const char* key, const std::string& where) {
  if (!object.is_object() || !object.contains(key) || !object[key].is_number())
    throw Error(where + ": missing number '" + key + "'");
  return object[key].get<double>();
}

// The shapes of the folder: the files the summary lists (by name inside DIR, so a
// moved folder still works), else every DIR/shape_*.obj|ply in name order.
std::vector<std::string> ShapeFiles(const std::string& dir, const nlohmann::json& summary) {
  std::vector<std::string> files;
  if (summary.contains("files") && summary["files"].is_array() && !summary["files"].empty()) {
    for (const auto& f : summary["files"]) {
      if (!f.is_string()) throw Error(dir + "/summary.json: 'files' must list file names");
      const std::string path = (fs::path(dir) / fs::path(f.get<std::string>()).filename()).string();
      if (!fs::exists(path)) throw Error(path + ": listed in summary.json but missing");
      files.push_back(path);
    }
    return files;
  }
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    const std::string ext = MeshExtension(name);
    if (name.rfind("shape_", 0) == 0 && (ext == "obj" || ext == "ply")) files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  return files;
}

// The per-step energies the summary reports, in its scale, or empty when it has
// none that render knows how to read. `kind` and `scale` say which command wrote
// it: interpolation (K^2 W, "steps_K" present) or extrapolation (W: "initial" is
// step 1, steps[] carry the index of their deformed shape).
std::vector<EnergySplit> SummarySteps(const nlohmann::json& summary, size_t num_shapes, const std::string& where,
                                      std::string* kind, double* scale) {
  auto split = [&](const nlohmann::json& j) {
    EnergySplit e;
    e.membrane = Number(j, "membrane", where);
    e.bending = Number(j, "bending", where);
    e.total = Number(j, "total", where);
    return e;
  };
  std::vector<EnergySplit> steps;
  const nlohmann::json& list = summary.contains("steps") ? summary["steps"] : nlohmann::json::array();
  if (summary.contains("spline")) {
    // A spline (spline.cc): K + 1 shapes, or K for a periodic one (its wrap-around step
    // is drawn by repeating the first shape at the end); per-step dissipation K^2 W and
    // per-shape acceleration, totals only.
    const double K = Number(summary, "steps_K", where);
    const bool periodic = summary["spline"] == "periodic";
    if ((periodic ? K : K + 1) != double(num_shapes))
      throw Error(where + ": steps_K = " + std::to_string(int(K)) + " but the folder has " +
                  std::to_string(num_shapes) + " shapes");
    *kind = "spline";
    *scale = K * K;
    return steps;
  } else if (summary.contains("steps_K")) {
    const double K = Number(summary, "steps_K", where);
    if (K + 1 != double(num_shapes))
      throw Error(where + ": steps_K = " + std::to_string(int(K)) + " but the folder has " +
                  std::to_string(num_shapes) + " shapes");
    *kind = "interpolation";
    *scale = K * K;
    for (const auto& step : list) steps.push_back(split(step));
  } else if (summary.contains("initial")) {
    *kind = "extrapolation";
    *scale = 1.0;
    steps.assign(num_shapes - 1, EnergySplit{NAN, NAN, NAN});
    steps[0] = split(summary["initial"]);
    for (const auto& step : list) {
      const int k = static_cast<int>(Number(step, "shape", where));
      if (k >= 1 && k < int(num_shapes)) steps[k - 1] = split(step);
    }
  } else {
    *kind = "path";
    *scale = 1.0;
  }
  if (!steps.empty() && steps.size() != num_shapes - 1)
    throw Error(where + ": " + std::to_string(steps.size()) + " steps for " + std::to_string(num_shapes) + " shapes");
  return steps;
}

std::string Format(double x) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%.17g", x);
  return buffer;
}

// Runs argv[0] with the arguments (no shell); returns its exit code, 127 if it could
// not be started.
int RunProcess(const std::vector<std::string>& args) {
  std::vector<char*> argv;
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) throw Error(std::string("render: cannot start a process: ") + std::strerror(errno));
  if (pid == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) throw Error(std::string("render: waiting for the renderer: ") + std::strerror(errno));
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

// A folder for the renderer's input, removed when done.
struct ScratchDir {
  std::string path;
  explicit ScratchDir(const std::string& parent) {
    std::string pattern = (fs::path(parent) / ".render_XXXXXX").string();
    if (!mkdtemp(pattern.data())) throw Error(parent + ": cannot create a scratch folder (" + std::strerror(errno) + ")");
    path = pattern;
  }
  ~ScratchDir() {
    std::error_code ignored;
    fs::remove_all(path, ignored);
  }
};

// ------------------------------------------------ the operations' folders
//
// transport, combine, holonomy, triangle and modes write named shapes instead of a
// path; each is drawn as rows of panels (a shape, optionally coloured by a per-face
// value on one of a few shared scales) with a plot, and the numbers the pictures
// rest on are recomputed from the shapes and compared with summary.json ("checks").

struct Panel {
  std::string title;
  int shape = 0;               // index into Operation::files
  std::vector<double> values;  // per face; empty: neutral grey
  std::string scale;           // key of Operation::scales
  int row = 0;
};

struct Operation {
  std::string kind;
  std::vector<std::string> files;  // the shapes, full paths
  InputShapes in;
  std::vector<Panel> panels;
  std::map<std::string, std::string> scales;  // key -> colour bar label
  nlohmann::json checks = nlohmann::json::array();
  nlohmann::json plot = nlohmann::json::object();
};

// The folder kind a summary belongs to: an operation's name, or "" for a path
// (interpolation, extrapolation, spline).
std::string OperationKind(const nlohmann::json& summary) {
  if (summary.contains("methods") && summary.contains("differences")) return "combine";
  if (summary.contains("holonomy_l2")) return "holonomy";
  if (summary.contains("edge_lengths") && summary.contains("vertex_distances")) return "triangle";
  if (summary.contains("metric") && summary.contains("modes")) return "modes";
  if (summary.contains("variation_energy") && summary.contains("base_path_energy")) return "transport";
  return "";
}

std::string InFolder(const std::string& dir, const std::string& file) {
  const std::string path = (fs::path(dir) / fs::path(file).filename()).string();
  if (!fs::exists(path)) throw Error(path + ": listed in summary.json but missing");
  return path;
}

// The file of a named shape of the folder (NAME.obj or NAME.ply).
std::string NamedShape(const std::string& dir, const std::string& name) {
  for (const char* ext : {".obj", ".ply"}) {
    const fs::path path = fs::path(dir) / (name + ext);
    if (fs::exists(path)) return path.string();
  }
  throw Error((fs::path(dir) / name).string() + ".obj: missing (render needs it to draw this folder)");
}

// Per-vertex values moved to the faces: the mean of the face's three vertices.
std::vector<double> FaceMeans(const Topology& topology, const Eigen::VectorXd& vertex_values) {
  std::vector<double> values(topology.num_faces());
  for (int f = 0; f < topology.num_faces(); ++f)
    values[f] = (vertex_values[topology.faces(f, 0)] + vertex_values[topology.faces(f, 1)] +
                 vertex_values[topology.faces(f, 2)]) / 3.0;
  return values;
}

std::vector<double> Displacement(const Topology& topology, const Positions& from, const Positions& to) {
  return FaceMeans(topology, (to - from).rowwise().norm());
}

std::vector<double> StepTotals(const Topology& topology, const Positions& a, const Positions& b,
                               const Material& material) {
  const LocalDissipation local = FaceDissipation(topology, a, b, material);
  return std::vector<double>(local.total.data(), local.total.data() + local.total.size());
}

void AddCheck(Operation* op, const std::string& name, double computed, const nlohmann::json& reported) {
  const double r = reported.get<double>();
  op->checks.push_back({{"name", name},
                        {"computed", computed},
                        {"summary", r},
                        {"relative_difference", std::abs(computed - r) / std::max(std::abs(r), 1e-300)}});
}

void AddEnergyChecks(Operation* op, const std::string& name, const EnergySplit& e, const nlohmann::json& reported) {
  AddCheck(op, name + ".membrane", e.membrane, reported.at("membrane"));
  AddCheck(op, name + ".bending", e.bending, reported.at("bending"));
  AddCheck(op, name + ".total", e.total, reported.at("total"));
}

// Loads the files (one connectivity) into op->in.
void LoadShapes(Operation* op) { op->in = LoadInputShapes(op->files); }

int AddFile(Operation* op, const std::string& path) {
  op->files.push_back(path);
  return static_cast<int>(op->files.size()) - 1;
}

// Which of `count` shapes of a long path are drawn: at most `at_most`, evenly spaced,
// the first and the last always (the plot and the checks cover every step).
std::vector<bool> Drawn(size_t count, size_t at_most) {
  std::vector<bool> drawn(count, count <= at_most);
  if (count <= at_most) return drawn;
  for (size_t i = 0; i < at_most; ++i)
    drawn[static_cast<size_t>(std::lround(double(i) * (count - 1) / (at_most - 1)))] = true;
  return drawn;
}

// Adds the files the summary lists whose name is PREFIX_KK (a written path), in order;
// at least `min_count` of them.
std::vector<int> AddListedPath(const std::string& dir, const nlohmann::json& summary, const std::string& prefix,
                               size_t min_count, Operation* op) {
  std::vector<int> indices;
  for (const auto& f : summary.at("files")) {
    const std::string name = fs::path(f.get<std::string>()).stem().string();
    if (name.rfind(prefix + "_", 0) == 0) indices.push_back(AddFile(op, InFolder(dir, f.get<std::string>())));
  }
  if (indices.size() < min_count)
    throw Error(dir + "/summary.json: fewer than " + std::to_string(min_count) + " " + prefix + "_* shapes listed");
  return indices;
}

// The folder of a ladder (transport, holonomy): the path PREFIX_* drawn in row 0 as
// "TITLE k", the result `end_name` and the variation; loads the shapes.
struct LadderFolder {
  std::vector<int> path;
  int end = 0, variation = 0;
};
LadderFolder AddLadderFolder(const std::string& dir, const nlohmann::json& summary, const std::string& prefix,
                             size_t min_count, const std::string& end_name, const std::string& title, Operation* op) {
  LadderFolder f;
  f.path = AddListedPath(dir, summary, prefix, min_count, op);
  f.end = AddFile(op, NamedShape(dir, end_name));
  f.variation = AddFile(op, NamedShape(dir, "variation"));
  LoadShapes(op);
  for (size_t k = 0; k < f.path.size(); ++k) op->panels.push_back({title + std::to_string(k), f.path[k], {}, "", 0});
  return f;
}

// Transport: the base path (row 0), the variation at its start and the transported
// one at its end coloured by their displacement from the base shape (row 1).
void TransportOperation(const std::string& dir, const nlohmann::json& summary, const Material& material, Operation* op) {
  const LadderFolder f = AddLadderFolder(dir, summary, "base", 2, "transported", "base s_", op);
  const std::vector<int>& base = f.path;
  const int transported = f.end, variation = f.variation;
  const Topology& t = op->in.topology;
  const auto& s = op->in.shapes;
  const int n = static_cast<int>(base.size()) - 1;
  op->panels.push_back({"variation at s_0", variation, Displacement(t, s[base[0]], s[variation]), "displacement", 1});
  op->panels.push_back({"transported to s_" + std::to_string(n), transported,
                        Displacement(t, s[base[n]], s[transported]), "displacement", 1});
  op->scales["displacement"] = "|variation shape - base shape| per vertex (face mean)";
  AddEnergyChecks(op, "variation_energy", ElasticEnergy(t, s[base[0]], s[variation], material),
                  summary.at("variation_energy"));
  AddEnergyChecks(op, "transported_energy", ElasticEnergy(t, s[base[n]], s[transported], material),
                  summary.at("transported_energy"));
}

// Combine: A, B, C (row 0) and their pairwise differences after rigid alignment,
// drawn on the first of each pair (row 1).
void CombineOperation(const std::string& dir, const nlohmann::json& summary, Operation* op) {
  std::vector<std::string> names;
  for (const auto& [name, method] : summary.at("methods").items()) {
    names.push_back(name);
    AddFile(op, InFolder(dir, method.at("file").get<std::string>()));
  }
  LoadShapes(op);
  const Topology& t = op->in.topology;
  const auto& s = op->in.shapes;
  for (size_t i = 0; i < names.size(); ++i) op->panels.push_back({"(" + names[i] + ")", int(i), {}, "", 0});
  for (size_t i = 0; i < names.size(); ++i)
    for (size_t j = i + 1; j < names.size(); ++j) {
      const Eigen::VectorXd d = (RigidlyAligned(s[j], s[i]) - s[i]).rowwise().norm();
      op->panels.push_back({names[i] + " - " + names[j], int(i), FaceMeans(t, d), "difference", 1});
      AddCheck(op, "differences." + names[i] + names[j], d.maxCoeff(), summary.at("differences").at(names[i] + names[j]));
    }
  op->scales["difference"] = "distance between the results per vertex, after rigid alignment (face mean)";
}

// Holonomy: the loop (row 0); the variation, the returned variation (coloured by
// displacement from V0) and their difference (row 1).
void HolonomyOperation(const std::string& dir, const nlohmann::json& summary, Operation* op) {
  const LadderFolder f = AddLadderFolder(dir, summary, "loop", 4, "returned", "loop ", op);
  const std::vector<int>& loop = f.path;
  const int returned = f.end, variation = f.variation;
  const Topology& t = op->in.topology;
  const auto& s = op->in.shapes;
  const Positions& v0 = s[loop[0]];
  op->panels.push_back({"start", variation, Displacement(t, v0, s[variation]), "displacement", 1});
  op->panels.push_back({"return", returned, Displacement(t, v0, s[returned]), "displacement", 1});
  op->panels.push_back({"return - start", returned, Displacement(t, s[variation], s[returned]), "difference", 1});
  op->scales["displacement"] = "|variation shape - V0| per vertex (face mean)";
  op->scales["difference"] = "|returned - start| per vertex (face mean)";
  // The L2(V0) norms of transport.h: lumped vertex areas of V0 as weights.
  const Eigen::VectorXd a = LumpedVertexAreas(t, v0);
  const auto l2 = [&](const Positions& x, const Positions& y) {
    return std::sqrt((a.array() * (x - y).rowwise().squaredNorm().array()).sum());
  };
  AddCheck(op, "holonomy_l2", l2(s[returned], s[variation]), summary.at("holonomy_l2"));
  AddCheck(op, "variation_l2", l2(s[variation], v0), summary.at("variation_l2"));
}

// Triangle: one row per edge geodesic, one per spoke, the barycenter; the plot
// compares d(M, P_t) with the flat triangle's value.
void TriangleOperation(const std::string& dir, const nlohmann::json& summary, const Material& material,
                       Operation* op) {
  std::map<std::string, std::vector<int>> paths;  // edge0, spoke0, ...
  for (const std::string kind : {"edge", "spoke"})
    for (int e = 0; e < 3; ++e) paths[kind + std::to_string(e)] = AddListedPath(dir, summary, kind + std::to_string(e), 2, op);
  const int barycenter = AddFile(op, NamedShape(dir, "barycenter"));
  LoadShapes(op);
  const Topology& t = op->in.topology;
  const auto& s = op->in.shapes;
  const char* vertex[] = {"V0", "V1", "V2"};
  op->panels.push_back({"barycenter M", barycenter, {}, "", 3});
  for (const std::string kind : {"edge", "spoke"})
    for (int e = 0; e < 3; ++e) {
      const std::vector<int>& files = paths[kind + std::to_string(e)];
      Path path;
      // Edges: a row each; spokes: their middle shapes, in the barycenter's row.
      const bool edge = kind == "edge";
      const std::vector<bool> drawn = Drawn(files.size(), 5);
      for (size_t k = 0; k < files.size(); ++k) {
        path.push_back(s[files[k]]);
        const std::string what = edge ? std::string(vertex[e]) + " -> " + vertex[(e + 1) % 3]
                                      : std::string("M -> ") + vertex[e];
        char t[16];
        std::snprintf(t, sizeof t, "%.2g", double(k) / (files.size() - 1));
        if (edge ? drawn[k] : 2 * k == files.size() - 1 || 2 * k + 1 == files.size() - 1)
          op->panels.push_back({what + ", t = " + t, files[k], {}, "", edge ? e : 3});
      }
      const double length = EvaluatePathEnergy(t, path, material).length;
      if (kind == "edge")
        AddCheck(op, "edge_lengths[" + std::to_string(e) + "]", length, summary.at("edge_lengths").at(e));
      else
        AddCheck(op, "vertex_distances[" + std::to_string(e) + "]", length, summary.at("vertex_distances").at(e));
    }
  op->plot = {{"points", summary.at("points")}};
}

// Modes: each mode as a displaced shape coloured by its displacement (row 0), the
// shot coloured by the local dissipation of the step ending at each shape (row 1).
void ModesOperation(const std::string& dir, const nlohmann::json& summary, const Material& material, Operation* op) {
  const int base = AddFile(op, NamedShape(dir, "shape"));
  std::vector<int> modes, shots;
  nlohmann::json eigenvalues = nlohmann::json::array();
  for (const auto& m : summary.at("modes")) {
    modes.push_back(AddFile(op, InFolder(dir, m.at("file").get<std::string>())));
    eigenvalues.push_back(m.at("eigenvalue"));
  }
  const bool shot = summary.contains("shot");
  if (shot)
    for (const auto& f : summary["shot"].at("files")) shots.push_back(AddFile(op, InFolder(dir, f.get<std::string>())));
  LoadShapes(op);
  const Topology& t = op->in.topology;
  const auto& s = op->in.shapes;
  for (size_t i = 0; i < modes.size(); ++i) {
    char title[64];
    std::snprintf(title, sizeof title, "mode %zu: %.4g", i, eigenvalues[i].get<double>());
    op->panels.push_back({title, modes[i], Displacement(t, s[base], s[modes[i]]), "mode", 0});
  }
  op->scales["mode"] = "mode displacement per vertex (each scaled to 10 % of the bounding box, face mean)";
  nlohmann::json steps = nlohmann::json::array();
  if (shot) {
    const nlohmann::json& reported = summary["shot"].at("step_energies");
    const std::vector<bool> drawn = Drawn(shots.size(), 7);
    for (size_t k = 0; k < shots.size(); ++k) {
      const bool first = k == 0;
      if (drawn[k])
        op->panels.push_back({"shot s_" + std::to_string(k), shots[k],
                              first ? std::vector<double>() : StepTotals(t, s[shots[k - 1]], s[shots[k]], material),
                              first ? "" : "step", 1});
      if (first) continue;
      const EnergySplit e = ElasticEnergy(t, s[shots[k - 1]], s[shots[k]], material);
      AddEnergyChecks(op, "shot.step_energies[" + std::to_string(k - 1) + "]", e, reported.at(k - 1));
      steps.push_back(EnergyJson(e));
    }
    op->scales["step"] = "local dissipation W[s_{k-1}, s_k] per face";
    op->plot["expected_step_energy"] = summary["shot"].at("expected_step_energy");
    op->plot["shot_mode"] = summary["shot"].at("mode");
  }
  op->plot["eigenvalues"] = eigenvalues;
  op->plot["steps"] = steps;
}

// The data of an operation's pictures, DIR/render.json; returns the operation.
Operation OperationData(const std::string& dir, const std::string& kind, const nlohmann::json& summary,
                        const Material& material) {
  Operation op;
  op.kind = kind;
  if (kind == "transport") TransportOperation(dir, summary, material, &op);
  if (kind == "combine") CombineOperation(dir, summary, &op);
  if (kind == "holonomy") HolonomyOperation(dir, summary, &op);
  if (kind == "triangle") TriangleOperation(dir, summary, material, &op);
  if (kind == "modes") ModesOperation(dir, summary, material, &op);
  return op;
}

nlohmann::json OperationJson(const Operation& op) {
  nlohmann::json panels = nlohmann::json::array();
  for (const Panel& p : op.panels)
    panels.push_back({{"title", p.title},
                      {"shape", fs::path(op.files[p.shape]).filename().string()},
                      {"index", p.shape},
                      {"row", p.row},
                      {"scale", p.scale.empty() ? nlohmann::json(nullptr) : nlohmann::json(p.scale)},
                      {"values", p.values.empty() ? nlohmann::json(nullptr) : nlohmann::json(p.values)}});
  double max_difference = 0.0;
  for (const auto& c : op.checks) max_difference = std::max(max_difference, c.at("relative_difference").get<double>());
  return {{"kind", op.kind},
          {"carrier", "face"},
          {"faces", op.in.topology.num_faces()},
          {"panels", panels},
          {"scales", op.scales},
          {"checks", op.checks},
          {"summary_max_relative_difference", max_difference},
          {"plot", op.plot}};
}

// The paper's Fig. 4 statistic of a geodesic (path_statistics.h): how far its edge
// lengths and dihedral angles are from the linear blend of its ends'; null for other
// kinds and for a single step.
nlohmann::json LinearDeviationJson(const std::string& kind, const InputShapes& in) {
  if (kind != "interpolation" || in.shapes.size() < 3) return nullptr;
  const LinearDeviation d = PathLinearDeviation(in.topology, in.shapes);
  constexpr double kDegrees = 180.0 / M_PI;
  return {{"max_length_relative", d.max_length},
          {"max_length_relative_without_worst", d.max_length_without_worst},
          {"max_angle_degrees", d.max_angle * kDegrees},
          {"max_angle_degrees_without_worst", d.max_angle_without_worst * kDegrees},
          {"omitted_fraction", d.omit_fraction},
          {"edges", d.edges},
          {"hinges", d.hinges}};
}

// The view of the pictures: the scene's "render" section (--scene), flags win.
RenderSettings WithScene(const RenderSettings& settings) {
  RenderSettings s = settings;
  if (s.scene.empty()) {
    if (s.dir.empty()) throw Error("render: give DIR or --scene SCENE");
    return s;
  }
  SceneReader scene = OpenScene(s.scene);
  std::string dir;
  scene.Object("output").FilePath("dir", &dir);
  if (s.dir.empty()) s.dir = dir;
  if (s.dir.empty()) throw Error(s.scene + ": output.dir: missing (render --scene draws the scene's output folder)");
  RenderView view;
  ReadRenderView(scene, &view);
  if (s.up == "auto") s.up = view.up;
  if (!s.azimuth) s.azimuth = view.azimuth;
  if (!s.elevation) s.elevation = view.elevation;
  return s;
}

// Runs the renderer on the shapes of `in` (passed as a scratch geometry file) with the
// view options and `extra` arguments.
void RunRenderer(const RenderSettings& s, const std::string& python, const std::string& script, const InputShapes& in,
                 const std::vector<std::string>& extra) {
  ScratchDir scratch(s.dir);
  nlohmann::json geometry = {{"faces", nlohmann::json::array()}};
  for (int f = 0; f < in.topology.num_faces(); ++f)
    geometry["faces"].push_back({in.topology.faces(f, 0), in.topology.faces(f, 1), in.topology.faces(f, 2)});
  geometry["shapes"] = nlohmann::json::array();
  for (const Positions& shape : in.shapes)
    geometry["shapes"].push_back(std::vector<double>(shape.data(), shape.data() + shape.size()));
  const std::string geometry_path = scratch.path + "/geometry.json";
  internal::WriteTextFileAtomically(geometry_path, geometry.dump());
  std::vector<std::string> args = {python, script, s.dir, "--geometry", geometry_path, "--width",
                                   std::to_string(s.width),
                                   "--up=" + s.up};  // "=": argparse would take "-x" for an option
  if (s.azimuth) args.push_back("--azimuth=" + Format(*s.azimuth));
  if (s.elevation) args.push_back("--elevation=" + Format(*s.elevation));
  args.insert(args.end(), extra.begin(), extra.end());
  const int code = RunProcess(args);
  if (code == 127) throw Error("render: cannot run " + python + " " + script);
  if (code != 0) throw Error("render: the renderer (" + script + ") failed, exit code " +
                             std::to_string(code) + " (its message is above)");
}

int Render(const RenderSettings& settings) {
  const RenderSettings s = WithScene(settings);
  const std::string dir = s.dir;
  if (!fs::is_directory(dir)) throw Error(dir + ": no such folder (give the --out folder of a command)");
  // The renderer, checked before anything is written; it lies next to the shipped data
  // (ShareDir), in the build tree as in an installation.
  const char* python_env = std::getenv("SHELLSPACE_PYTHON");
  const std::string python = python_env && *python_env ? python_env : "/usr/bin/python3";
  const std::string script = ShareDir() + "/render.py";
  if (!s.data_only && access(python.c_str(), X_OK) != 0)
    throw Error("render: cannot run " + python + " (install python3 and python3-matplotlib, or set SHELLSPACE_PYTHON)");
  if (!s.data_only && access(script.c_str(), R_OK) != 0)
    throw Error("render: the renderer " + script + " is missing (install the tool with cmake --install)");
  const std::string summary_path = (fs::path(dir) / "summary.json").string();
  if (!fs::exists(summary_path))
    throw Error(summary_path + ": missing (render reads the material and the numbers to check from the summary "
                "that every command writes with --out)");
  const nlohmann::json summary = ReadJsonFile(summary_path);
  // combine's summary keeps the material in each method's part.
  const nlohmann::json& material_json =
      summary.contains("material") || !summary.contains("methods") || summary["methods"].empty()
              ? summary.value("material", nlohmann::json(nullptr))
              : summary["methods"].begin()->value("material", nlohmann::json(nullptr));
  if (material_json.is_null()) throw Error(summary_path + ": missing 'material'");
  Material material;
  material.mu = Number(material_json, "mu", summary_path);
  material.lambda = Number(material_json, "lambda", summary_path);
  material.bending_weight = Number(material_json, "bending_weight", summary_path);
  material.Validate();
  const auto or_default = [&](const std::string& value, const char* name) {
    return value.empty() ? (fs::path(dir) / name).string() : value;
  };

  const std::string operation = OperationKind(summary);
  if (!operation.empty()) {
    const Operation op = OperationData(dir, operation, summary, material);
    const nlohmann::json data = OperationJson(op);
    const std::string json_path = (fs::path(dir) / "render.json").string();
    internal::WriteTextFileAtomically(json_path, data.dump(2) + "\n");
    const double max_difference = data["summary_max_relative_difference"].get<double>();
    std::printf("wrote %s (%s: %zu panels, %zu numbers checked against summary.json, largest relative difference "
                "%.3g)\n", json_path.c_str(), operation.c_str(), op.panels.size(), op.checks.size(), max_difference);
    if (max_difference > kSummaryTolerance)
      std::cerr << "shellspace: warning: numbers recomputed from the shapes differ from summary.json's by up to "
                << max_difference << " (relative): were the shapes or the summary changed?\n";
    if (s.data_only) return 0;
    RunRenderer(s, python, script, op.in,
                {"--operation", json_path, "--strip", or_default(s.strip, "strip.png"), "--plot",
                 or_default(s.plot, "plot.png")});
    return 0;
  }

  std::vector<std::string> files = ShapeFiles(dir, summary);
  if (files.size() < 2)
    throw Error(dir + ": " + std::to_string(files.size()) + " shapes found (shape_*.obj or .ply); a path needs two or more");
  InputShapes in = LoadInputShapes(files);  // mismatched shapes: an error naming the file
  std::string kind;
  double scale = 1.0;
  const std::vector<EnergySplit> reported = SummarySteps(summary, files.size(), summary_path, &kind, &scale);
  if (kind == "spline" && summary["spline"] == "periodic") {
    // A periodic spline's last step returns to its first shape: the strip ends with
    // that shape again, coloured by the step, and the plot has all K steps.
    files.push_back(files.front());
    in.shapes.push_back(in.shapes.front());
  }

  // Per-face dissipation of every step, in the summary's scale.
  const int num_steps = static_cast<int>(files.size()) - 1;
  const int num_faces = in.topology.num_faces();
  std::ostringstream csv;
  csv << "step,face,area,membrane,bending,total\n";
  nlohmann::json steps = nlohmann::json::array();
  double max_difference = 0.0;
  for (int k = 1; k <= num_steps; ++k) {
    LocalDissipation local = FaceDissipation(in.topology, in.shapes[k - 1], in.shapes[k], material);
    local.membrane *= scale;
    local.bending *= scale;
    local.total *= scale;
    for (int f = 0; f < num_faces; ++f) {
      csv << k << ',' << f << ',' << Format(local.area[f]) << ',' << Format(local.membrane[f]) << ','
          << Format(local.bending[f]) << ',' << Format(local.total[f]) << '\n';
    }
    const EnergySplit sum = local.Sum();
    nlohmann::json step = {{"step", k}, {"membrane", sum.membrane}, {"bending", sum.bending}, {"total", sum.total}};
    if (!reported.empty() && std::isfinite(reported[k - 1].total)) {
      const EnergySplit& r = reported[k - 1];
      const double difference = std::max({std::abs(sum.membrane - r.membrane), std::abs(sum.bending - r.bending),
                                          std::abs(sum.total - r.total)}) /
                                std::max(std::abs(r.total), 1e-300);
      step["summary"] = EnergyJson(r);
      step["relative_difference"] = difference;
      max_difference = std::max(max_difference, difference);
    }
    steps.push_back(step);
  }
  std::vector<std::string> names;
  for (const std::string& f : files) names.push_back(fs::path(f).filename().string());
  const nlohmann::json data = {
          {"kind", kind},
          {"scale", scale},
          {"quantity", kind == "interpolation" || kind == "spline" ? "dissipation rate K^2 W[s_{k-1}, s_k]"
                                                                    : "step energy W[s_{k-1}, s_k]"},
          {"acceleration", kind == "spline" ? summary.at("acceleration") : nlohmann::json(nullptr)},
          {"carrier", "face"},
          {"shapes", names},
          {"faces", num_faces},
          {"material", summary["material"]},
          {"steps", steps},
          {"summary_max_relative_difference", reported.empty() ? nlohmann::json(nullptr) : nlohmann::json(max_difference)},
          {"linear_deviation", LinearDeviationJson(kind, in)}};
  const std::string csv_path = (fs::path(dir) / "dissipation.csv").string();
  const std::string json_path = (fs::path(dir) / "dissipation.json").string();
  internal::WriteTextFileAtomically(csv_path, csv.str());
  internal::WriteTextFileAtomically(json_path, data.dump(2) + "\n");
  std::printf("wrote %s and %s (%d steps x %d faces, %s)\n", csv_path.c_str(), json_path.c_str(), num_steps,
              num_faces, data["quantity"].get<std::string>().c_str());
  if (!reported.empty() && max_difference > kSummaryTolerance)
    std::cerr << "shellspace: warning: the shapes' step energies differ from summary.json's by up to "
              << max_difference << " (relative): were the shapes or the summary changed?\n";
  if (s.data_only) return 0;

  std::vector<std::string> extra = {"--strip", or_default(s.strip, "strip.png"), "--plot",
                                    or_default(s.plot, "dissipation.png"), "--quantity", s.quantity};
  if (!s.no_html) {
    extra.push_back("--html");
    extra.push_back(or_default(s.html, "view.html"));
  }
  if (s.density) extra.push_back("--density");
  RunRenderer(s, python, script, in, extra);
  return 0;
}

}  // namespace

void ReadRenderView(SceneReader& scene, RenderView* view) {
  if (!scene.Has("render")) return;
  SceneReader r = scene.Object("render");
  r.Choice("up", &view->up, {"auto", "+x", "-x", "+y", "-y", "+z", "-z"});
  double azimuth = 0.0, elevation = 0.0;
  if (r.Has("azimuth")) {
    r.Number("azimuth", &azimuth, -360.0, 360.0);
    view->azimuth = azimuth;
  }
  if (r.Has("elevation")) {
    r.Number("elevation", &elevation, -90.0, 90.0);
    view->elevation = elevation;
  }
  r.Finish();
}

void RegisterRenderCommand(CLI::App* app) {
  auto s = std::make_shared<RenderSettings>();
  CLI::App* command = app->add_subcommand(
      "render",
      "Pictures of an output folder. A path (interpolate, extrapolate, spline): DIR/strip.png (shapes coloured by "
      "local dissipation), DIR/dissipation.png (per-step membrane and bending), DIR/view.html (interactive), and "
      "the per-face data DIR/dissipation.csv and DIR/dissipation.json. An operation (transport, combine, holonomy, "
      "triangle, modes): DIR/strip.png (its shapes in rows, coloured by displacement, difference or dissipation), "
      "DIR/plot.png and DIR/render.json (the drawn values and the numbers checked against summary.json).");
  command->add_option("DIR", s->dir, "the --out folder of a command (default with --scene: the scene's output.dir)");
  command->add_option("--scene", s->scene,
                      "take DIR and the view (the scene's \"render\" section: up, azimuth, elevation) from this scene");
  command->add_option("--strip", s->strip, "PNG of the shapes side by side (default DIR/strip.png)");
  command->add_option("--plot", s->plot, "PNG of the per-step dissipation (default DIR/dissipation.png; an "
                      "operation's plot: DIR/plot.png)");
  command->add_option("--html", s->html, "self-contained interactive view (default DIR/view.html)");
  command->add_flag("--no-html", s->no_html, "do not write the interactive view");
  command->add_flag("--data-only", s->data_only, "write only the side files (dissipation.csv and .json, or render.json; no Python)");
  command->add_option("--quantity", s->quantity, "what colours the shapes: total, membrane or bending")
      ->check(CLI::IsMember({"total", "membrane", "bending"}))
      ->capture_default_str();
  command->add_flag("--density", s->density, "colour by energy per undeformed face area instead of per face");
  command->add_option("--width", s->width, "width of the strip in pixels")
      ->check(CLI::Range(200, 20000))
      ->capture_default_str();
  command->add_option("--up", s->up,
                      "model axis shown upwards (+x, -x, +y, -y, +z, -z; auto: +y when it lies mostly in the view "
                      "plane, else the middle principal axis of the first shape)")
      ->check(CLI::IsMember({"auto", "+x", "-x", "+y", "-y", "+z", "-z"}))
      ->capture_default_str();
  command->add_option("--azimuth", s->azimuth, "turn of the view about the screen's vertical axis, degrees (default 20)")
      ->check(CLI::Range(-360.0, 360.0));
  command->add_option("--elevation", s->elevation, "tilt of the view about the screen's horizontal axis, degrees "
                      "(default 25)")
      ->check(CLI::Range(-90.0, 90.0));
  command->callback([s]() {
    const int code = Render(*s);
    if (code != 0) throw CommandFailed{code};
  });
}

}  // namespace cli
}  // namespace shellspace
