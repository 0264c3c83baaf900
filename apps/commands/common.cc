// What the subcommands share: loading inputs, JSON output, progress.
#include <stdlib.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <system_error>

#include "commands/commands.h"
#include "commands/scene.h"

#include "shellspace/input_files.h"
#include "shellspace/mesh_io.h"
#include "shellspace/path_io.h"
#include "io/file_io.h"
#include "shellspace/shape.h"

namespace shellspace {
namespace cli {

std::string ShareDir() {
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  if (error) throw Error("cannot find the running shellspace executable (/proc/self/exe: " + error.message() + ")");
  return (exe.parent_path() / SHELLSPACE_SHARE_FROM_BIN).lexically_normal().string();
}

std::string ShippedMesh(const std::string& name) {
  const std::string path = ShareDir() + "/data/" + name;
  if (!std::filesystem::is_regular_file(path))
    throw Error("the built-in example's mesh " + path +
                " is missing (give the shapes, or install the tool with cmake --install)");
  return path;
}

InputShapes LoadInputShapes(const std::vector<std::string>& paths) {
  InputShapes inputs;
  Shape first = LoadShape(paths.at(0));
  for (const std::string& note : first.notes) std::cerr << "shellspace: note: " << paths[0] << ": " << note << "\n";
  inputs.topology = std::move(first.topology);
  inputs.shapes.push_back(std::move(first.positions));
  for (size_t i = 1; i < paths.size(); ++i) inputs.shapes.push_back(LoadCompatiblePositions(paths[i], inputs.topology));
  inputs.extension = MeshExtension(paths[0]);
  return inputs;
}

void AddOutputFlags(CLI::App* command, OutputSettings* output, const std::string& out_help,
                    const std::string& progress, const std::string& json_details) {
  // Checked when parsed, before the run: a folder that cannot be written fails now,
  // not after the solve.
  command->add_option("--out", output->dir, out_help)->each([](const std::string& dir) { CheckOutputFolder(dir); });
  command->add_flag("--json", output->json, "print the summary as one JSON object (and no progress)" + json_details);
  command->add_flag("--quiet", output->quiet, "no " + (progress.empty() ? "" : progress + " ") + "progress on stderr");
  AddKeepUnconvergedFlag(command, &output->keep_unconverged);
}

std::string WriteShape(const std::string& dir, const std::string& name, const Positions& shape, const InputShapes& in) {
  if (dir.empty()) return "";
  CreateOutputFolder(dir);
  const std::string path = dir + "/" + name + "." + in.extension;
  WriteMesh(path, shape, in.topology.faces);
  return path;
}

int FinishRun(const OutputSettings& output, const std::string& out, const char* what, const nlohmann::json& summary,
              bool converged, const std::string& message, const std::string& text) {
  if (!out.empty()) WriteSummary(out, summary);
  if (output.json) {
    std::cout << summary.dump() << "\n";
  } else {
    std::printf("%s", text.c_str());
    if (!out.empty()) std::printf("wrote the shapes and summary.json to %s\n", out.c_str());
  }
  if (!converged) return ReportUnconverged(what, message, output.dir, output.keep_unconverged);
  return 0;
}

std::vector<std::string> ReadShapeList(const std::string& file) {
  std::string text;
  try {
    text = internal::ReadInputFile(file, /*allow_standard_input=*/true);
  } catch (const Error& e) {
    throw Error(file + ": cannot read the shape list (" + internal::ReasonOf(e, file) + ")");
  }
  const std::string name_in_errors = file == "-" ? "standard input" : file;
  // Names from standard input are relative to the working folder.
  const std::filesystem::path folder = file == "-" ? std::filesystem::path() : std::filesystem::path(file).parent_path();
  std::vector<std::string> paths;
  std::istringstream in(text);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    const std::string name = line.substr(first, line.find_last_not_of(" \t\r") - first + 1);
    const std::string path = (folder / name).lexically_normal().string();  // (an absolute name replaces the folder)
    try {
      CheckInputFile(path);
    } catch (const Error& e) {
      throw Error(name_in_errors + ":" + std::to_string(number) + ": " + path + ": " + internal::ReasonOf(e, path));
    }
    paths.push_back(path);
  }
  return paths;
}

void CollectionInputs::AddTo(CLI::App* command, const std::string& shapes_help) {
  command->add_option("SHAPE", shapes, shapes_help);
  command->add_option("--list", list,
                      "text file of mesh paths, one per line, relative to its folder (blank lines and # comments "
                      "ignored); added after the SHAPE arguments");
}

std::vector<std::string> CollectionInputs::Paths() const {
  std::vector<std::string> paths = shapes;
  if (!list.empty()) {
    const std::vector<std::string> listed = ReadShapeList(list);
    paths.insert(paths.end(), listed.begin(), listed.end());
  }
  return paths;
}

ProgressWithTimeLeft::ProgressWithTimeLeft(std::string what, bool quiet)
    : what_(std::move(what)), quiet_(quiet), start_(std::chrono::steady_clock::now()) {}

void ProgressWithTimeLeft::operator()(int done, int total, const std::string& detail) const {
  if (quiet_) return;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  std::cerr << Line(what_, done, total, detail, elapsed) << "\n";
}

namespace {

std::string Duration(double seconds) {
  char text[32];
  const long whole = std::lround(seconds);
  if (seconds < 60.0) std::snprintf(text, sizeof(text), "%.1f s", seconds);
  else if (whole < 3600) std::snprintf(text, sizeof(text), "%ldm %02lds", whole / 60, whole % 60);
  else std::snprintf(text, sizeof(text), "%ldh %02ldm", whole / 3600, whole % 3600 / 60);
  return text;
}

}  // namespace

std::string ProgressWithTimeLeft::Line(const std::string& what, int done, int total, const std::string& detail,
                                       double elapsed) {
  std::string line = what + " " + std::to_string(done) + "/" + std::to_string(total);
  if (!detail.empty()) line += ": " + detail;
  line += " (" + Duration(elapsed) + " elapsed";
  if (done > 0 && done < total) line += ", about " + Duration(elapsed * (total - done) / done) + " left";
  return line + ")";
}

void WriteSummary(const std::string& folder, const nlohmann::json& summary) {
  internal::WriteTextFileAtomically(folder + "/summary.json", summary.dump(2) + "\n");
}

std::string OutputFolder(const std::string& dir, bool converged, bool keep_unconverged) {
  return converged || keep_unconverged ? dir : "";
}

void CheckOutputFolder(const std::string& dir) {
  if (dir.empty()) return;
  namespace fs = std::filesystem;
  std::error_code error;
  fs::path existing = fs::absolute(dir, error).lexically_normal();
  if (error) throw internal::FileError(dir, "cannot use as output folder (" + error.message() + ")");
  // The deepest part of the path that exists: the folders below it would be created.
  while (!fs::exists(fs::symlink_status(existing, error)) && existing.has_relative_path())
    existing = existing.parent_path();
  if (!fs::is_directory(existing, error))
    throw internal::FileError(dir, "cannot create output folder (" + existing.string() + " is not a folder)");
  // access() says yes to root everywhere; a folder actually made answers for read-only
  // file systems and /proc-like trees too.
  std::string probe = (existing / ".shellspace_probe_XXXXXX").string();
  if (!mkdtemp(probe.data()))
    throw internal::FileError(dir, std::string(fs::equivalent(existing, dir, error) ? "cannot write into output folder ("
                                                                                    : "cannot create output folder (") +
                                       std::strerror(errno) + ")");
  rmdir(probe.c_str());
}

void CreateOutputFolder(const std::string& dir) {
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) throw internal::FileError(dir, "cannot create output folder (" + error.message() + ")");
}

int ReportUnconverged(const std::string& what, const std::string& message, const std::string& dir,
                      bool keep_unconverged) {
  std::cerr << "shellspace: error: " << what << " did not converge: " << message;
  if (!dir.empty() && keep_unconverged) std::cerr << "; wrote the unconverged result to " << dir;
  if (!dir.empty() && !keep_unconverged)
    std::cerr << "; nothing written to " << dir << " (--keep-unconverged writes the unconverged result)";
  std::cerr << "\n";
  return 3;
}

void AddKeepUnconvergedFlag(CLI::App* command, bool* keep_unconverged) {
  command->add_flag("--keep-unconverged", *keep_unconverged,
                    "write --out even if the solve does not converge (summary: \"converged\": false; exit code 3)");
}

std::function<void(const std::string&)> ProgressPrinter(bool quiet) {
  if (quiet) return nullptr;
  return [](const std::string& line) { std::cerr << line << "\n"; };
}

}  // namespace cli
}  // namespace shellspace
