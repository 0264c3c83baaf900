// shellspace render DIR: pictures of a path written by interpolate or extrapolate.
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
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands/commands.h"
#include "shellspace/dissipation.h"
#include "shellspace/mesh_io.h"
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
    // is not drawn); per-step dissipation K^2 W and per-shape acceleration, totals only.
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

int Render(const RenderSettings& s) {
  const std::string dir = s.dir;
  if (!fs::is_directory(dir)) throw Error(dir + ": no such folder (give the --out folder of interpolate or extrapolate)");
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
    throw Error(summary_path + ": missing (render reads the material and step energies from the summary that "
                "interpolate and extrapolate write with --out)");
  const nlohmann::json summary = ReadJsonFile(summary_path);
  if (!summary.contains("material")) throw Error(summary_path + ": missing 'material'");
  Material material;
  material.mu = Number(summary["material"], "mu", summary_path);
  material.lambda = Number(summary["material"], "lambda", summary_path);
  material.bending_weight = Number(summary["material"], "bending_weight", summary_path);
  material.Validate();

  const std::vector<std::string> files = ShapeFiles(dir, summary);
  if (files.size() < 2)
    throw Error(dir + ": " + std::to_string(files.size()) + " shapes found (shape_*.obj or .ply); a path needs two or more");
  const InputShapes in = LoadInputShapes(files);  // mismatched shapes: an error naming the file
  std::string kind;
  double scale = 1.0;
  const std::vector<EnergySplit> reported = SummarySteps(summary, files.size(), summary_path, &kind, &scale);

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
          {"summary_max_relative_difference", reported.empty() ? nlohmann::json(nullptr) : nlohmann::json(max_difference)}};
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

  // The renderer's input: geometry and file names; values come from the side files.
  ScratchDir scratch(dir);
  nlohmann::json geometry = {{"faces", nlohmann::json::array()}};
  for (int f = 0; f < num_faces; ++f)
    geometry["faces"].push_back({in.topology.faces(f, 0), in.topology.faces(f, 1), in.topology.faces(f, 2)});
  geometry["shapes"] = nlohmann::json::array();
  for (const Positions& shape : in.shapes)
    geometry["shapes"].push_back(std::vector<double>(shape.data(), shape.data() + shape.size()));
  const std::string geometry_path = scratch.path + "/geometry.json";
  internal::WriteTextFileAtomically(geometry_path, geometry.dump());

  const auto or_default = [&](const std::string& value, const char* name) {
    return value.empty() ? (fs::path(dir) / name).string() : value;
  };
  std::vector<std::string> args = {python,
                                   script,
                                   dir,
                                   "--geometry",
                                   geometry_path,
                                   "--strip",
                                   or_default(s.strip, "strip.png"),
                                   "--plot",
                                   or_default(s.plot, "dissipation.png"),
                                   "--quantity",
                                   s.quantity,
                                   "--width",
                                   std::to_string(s.width),
                                   "--up=" + s.up};  // "=": argparse would take "-x" for an option
  if (!s.no_html) {
    args.push_back("--html");
    args.push_back(or_default(s.html, "view.html"));
  }
  if (s.density) args.push_back("--density");
  const int code = RunProcess(args);
  if (code == 127) throw Error("render: cannot run " + python + " " + script);
  if (code != 0) throw Error("render: the renderer (" + script + ") failed, exit code " +
                             std::to_string(code) + " (its message is above)");
  return 0;
}

}  // namespace

void RegisterRenderCommand(CLI::App* app) {
  auto s = std::make_shared<RenderSettings>();
  CLI::App* command = app->add_subcommand(
      "render",
      "Pictures of an output folder of interpolate or extrapolate: DIR/strip.png (shapes coloured by local "
      "dissipation), DIR/dissipation.png (per-step membrane and bending), DIR/view.html (interactive), and the "
      "per-face data DIR/dissipation.csv and DIR/dissipation.json.");
  command->add_option("DIR", s->dir, "the --out folder of interpolate or extrapolate")->required();
  command->add_option("--strip", s->strip, "PNG of the shapes side by side (default DIR/strip.png)");
  command->add_option("--plot", s->plot, "PNG of the per-step dissipation (default DIR/dissipation.png)");
  command->add_option("--html", s->html, "self-contained interactive view (default DIR/view.html)");
  command->add_flag("--no-html", s->no_html, "do not write the interactive view");
  command->add_flag("--data-only", s->data_only, "write only dissipation.csv and dissipation.json (no Python)");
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
  command->callback([s]() {
    const int code = Render(*s);
    if (code != 0) throw CommandFailed{code};
  });
}

}  // namespace cli
}  // namespace shellspace
