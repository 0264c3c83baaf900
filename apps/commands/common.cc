// What the subcommands share: loading inputs, JSON output, progress.
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "commands/commands.h"
#include "commands/scene.h"

#include "shellspace/mesh_io.h"
#include "shellspace/path_io.h"
#include "io/file_io.h"
#include "shellspace/shape.h"

namespace shellspace {
namespace cli {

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

std::string WriteShape(const std::string& dir, const std::string& name, const Positions& shape, const InputShapes& in) {
  if (dir.empty()) return "";
  std::filesystem::create_directories(dir);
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

nlohmann::json EnergyJson(const EnergySplit& energy) {
  return {{"membrane", energy.membrane}, {"bending", energy.bending}, {"total", energy.total}};
}

void WriteSummary(const std::string& folder, const nlohmann::json& summary) {
  internal::WriteTextFileAtomically(folder + "/summary.json", summary.dump(2) + "\n");
}

std::string OutputFolder(const std::string& dir, bool converged, bool keep_unconverged) {
  return converged || keep_unconverged ? dir : "";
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

nlohmann::json ProblemJson(const Topology& topology, const std::vector<bool>& fixed, const Material& material) {
  return {{"peak_memory_mb", PeakMemoryMegabytes()},
          {"vertices", topology.num_vertices},
          {"faces", topology.num_faces()},
          {"fixed_vertices", std::count(fixed.begin(), fixed.end(), true)},
          {"material", {{"mu", material.mu}, {"lambda", material.lambda}, {"bending_weight", material.bending_weight}}}};
}

double PeakMemoryMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // kilobytes on Linux
}

std::function<void(const std::string&)> ProgressPrinter(bool quiet) {
  if (quiet) return nullptr;
  return [](const std::string& line) { std::cerr << line << "\n"; };
}

}  // namespace cli
}  // namespace shellspace
