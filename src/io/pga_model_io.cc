// The saved PGA model's folder (shellspace/pga_model_io.h).
#include "shellspace/pga_model_io.h"

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <system_error>

#include <nlohmann/json.hpp>

#include "io/file_io.h"
#include "shellspace/mesh_io.h"

namespace shellspace {
namespace {

namespace fs = std::filesystem;

constexpr char kFormat[] = "shellspace-pga-model";
constexpr int kVersion = 1;
constexpr char kModesMagic[8] = {'S', 'S', 'P', 'G', 'A', 'M', 'D', '1'};
constexpr std::size_t kModesHeader = sizeof(kModesMagic) + 2 * sizeof(std::int64_t);

static_assert(sizeof(double) == 8, "modes.bin stores IEEE doubles");

bool LittleEndian() {
  const std::uint16_t one = 1;
  unsigned char first;
  std::memcpy(&first, &one, 1);
  return first == 1;
}

std::string Join(const std::string& folder, const char* name) { return (fs::path(folder) / name).string(); }

void CheckModel(const PgaModel& model, const std::string& folder) {
  const Eigen::Index m = model.mean.rows();
  auto fail = [&folder](const std::string& message) { throw internal::FileError(folder, "cannot save: " + message); };
  if (m == 0 || model.faces.rows() == 0) fail("the model has no mesh");
  if (model.num_steps < 1) fail("K must be >= 1");
  if (!model.fixed.empty() && static_cast<Eigen::Index>(model.fixed.size()) != m) fail("the fixed mask's size");
  if (model.num_modes() > model.variances.size()) fail("more modes than variances");
  if (model.weights.size() != static_cast<std::size_t>(model.variances.size()))
    fail("one weight and one variance per training shape");
  for (const Positions& mode : model.modes)
    if (mode.rows() != m || !mode.allFinite()) fail("a mode of the wrong size or with non-finite values");
}

std::string ModesBytes(const PgaModel& model) {
  const std::int64_t header[2] = {model.num_modes(), static_cast<std::int64_t>(model.mean.rows())};
  std::string bytes(kModesMagic, sizeof(kModesMagic));
  bytes.append(reinterpret_cast<const char*>(header), sizeof(header));
  for (const Positions& mode : model.modes)
    bytes.append(reinterpret_cast<const char*>(mode.data()), sizeof(double) * mode.size());
  return bytes;
}

std::string ReadBytes(const std::string& path) {
  try {
    return internal::ReadInputFile(path);
  } catch (const Error& e) {
    throw internal::FileError(path, "cannot open (" + internal::ReasonOf(e, path) + ")");
  }
}

}  // namespace

void SaveModel(const std::string& folder, const PgaModel& model) {
  CheckModel(model, folder);
  if (!LittleEndian()) throw internal::FileError(folder, "cannot save: modes.bin is little-endian, this host is not");
  std::error_code error;
  fs::create_directories(folder, error);
  if (error) throw internal::FileError(folder, "cannot create the model folder (" + error.message() + ")");
  WriteMesh(Join(folder, "mean.ply"), model.mean, model.faces, MeshFormat::kPlyBinary);
  const std::string modes = Join(folder, "modes.bin");
  try {
    internal::WriteFileAtomically(modes, [&model](std::ostream& out) {
      const std::string bytes = ModesBytes(model);
      return static_cast<bool>(out.write(bytes.data(), static_cast<std::streamsize>(bytes.size())));
    });
  } catch (const Error& e) {
    throw internal::FileError(modes, e.what());
  }
  nlohmann::json fixed = nlohmann::json::array();
  for (std::size_t v = 0; v < model.fixed.size(); ++v)
    if (model.fixed[v]) fixed.push_back(v);
  const Eigen::VectorXd explained = model.ExplainedFractions();
  const nlohmann::json json = {
      {"format", kFormat},
      {"version", kVersion},
      {"vertices", model.mean.rows()},
      {"faces", model.faces.rows()},
      {"modes", model.num_modes()},
      {"steps_K", model.num_steps},
      {"material",
       {{"mu", model.material.mu},
        {"lambda", model.material.lambda},
        {"bending_weight", model.material.bending_weight}}},
      {"weights", model.weights},
      {"variances", std::vector<double>(model.variances.data(), model.variances.data() + model.variances.size())},
      {"explained_fractions", std::vector<double>(explained.data(), explained.data() + explained.size())},
      {"fixed_vertices", fixed},
      {"mean", "mean.ply"},
      {"modes_file", "modes.bin"}};
  internal::WriteTextFileAtomically(Join(folder, "model.json"), json.dump(2) + "\n");
}

PgaModel LoadModel(const std::string& folder) {
  std::error_code error;
  if (!fs::is_directory(folder, error)) throw internal::FileError(folder, "no such model folder");
  const std::string json_path = Join(folder, "model.json");
  if (!fs::exists(json_path, error))
    throw internal::FileError(folder, "not a PGA model folder (no model.json; `shellspace pga --out` writes one)");
  nlohmann::json json;
  try {
    json = nlohmann::json::parse(ReadBytes(json_path));
  } catch (const nlohmann::json::exception& e) {
    throw internal::FileError(json_path, std::string("malformed JSON (") + e.what() + ")");
  }
  PgaModel model;
  std::int64_t vertices = 0, num_modes = 0;
  try {
    if (!json.is_object() || json.value("format", "") != kFormat)
      throw internal::FileError(json_path, std::string("not a PGA model (\"format\" is not \"") + kFormat + "\")");
    if (json.at("version").get<int>() != kVersion)
      throw internal::FileError(
          json_path, "model version " + json.at("version").dump() + ", this build reads " + std::to_string(kVersion));
    vertices = json.at("vertices").get<std::int64_t>();
    num_modes = json.at("modes").get<std::int64_t>();
    model.num_steps = json.at("steps_K").get<int>();
    const nlohmann::json& material = json.at("material");
    model.material.mu = material.at("mu").get<double>();
    model.material.lambda = material.at("lambda").get<double>();
    model.material.bending_weight = material.at("bending_weight").get<double>();
    model.weights = json.at("weights").get<std::vector<double>>();
    const std::vector<double> variances = json.at("variances").get<std::vector<double>>();
    model.variances = Eigen::Map<const Eigen::VectorXd>(variances.data(), variances.size());
    if (vertices < 1 || num_modes < 0 || num_modes > static_cast<std::int64_t>(variances.size()) ||
        model.num_steps < 1 || model.weights.size() != variances.size())
      throw internal::FileError(json_path, "inconsistent counts (vertices, modes, steps_K, weights, variances)");
    for (const std::size_t v : json.at("fixed_vertices").get<std::vector<std::size_t>>()) {
      if (v >= static_cast<std::size_t>(vertices)) throw internal::FileError(json_path, "a fixed vertex out of range");
      model.fixed.resize(vertices, false);
      model.fixed[v] = true;
    }
  } catch (const nlohmann::json::exception& e) {
    throw internal::FileError(json_path, std::string("malformed model (") + e.what() + ")");
  }
  try {
    model.material.Validate();
  } catch (const Error& e) {
    throw internal::FileError(json_path, e.what());
  }
  if (!model.variances.allFinite()) throw internal::FileError(json_path, "non-finite variances");

  const std::string mean_path = Join(folder, "mean.ply");
  if (!fs::exists(mean_path, error)) throw internal::FileError(mean_path, "missing (the model's mean)");
  MeshData mean = ReadMesh(mean_path);
  if (mean.vertices.rows() != vertices)
    throw internal::FileError(mean_path, "has " + std::to_string(mean.vertices.rows()) + " vertices, model.json says " +
                                             std::to_string(vertices));
  model.mean = std::move(mean.vertices);
  model.faces = std::move(mean.faces);

  const std::string modes_path = Join(folder, "modes.bin");
  if (!LittleEndian()) throw internal::FileError(modes_path, "little-endian data, this host is not");
  const std::string bytes = ReadBytes(modes_path);
  const std::size_t expected = kModesHeader + sizeof(double) * 3 * vertices * num_modes;
  if (bytes.size() < kModesHeader || std::memcmp(bytes.data(), kModesMagic, sizeof(kModesMagic)) != 0)
    throw internal::FileError(modes_path, "not a modes file (bad magic)");
  std::int64_t header[2];
  std::memcpy(header, bytes.data() + sizeof(kModesMagic), sizeof(header));
  if (header[0] != num_modes || header[1] != vertices || bytes.size() != expected)
    throw internal::FileError(modes_path, "truncated or inconsistent with model.json (" + std::to_string(bytes.size()) +
                                              " bytes, expected " + std::to_string(expected) + ")");
  for (std::int64_t j = 0; j < num_modes; ++j) {
    Positions mode(vertices, 3);
    std::memcpy(mode.data(), bytes.data() + kModesHeader + sizeof(double) * 3 * vertices * j,
                sizeof(double) * 3 * vertices);
    if (!mode.allFinite()) throw internal::FileError(modes_path, "non-finite values");
    model.modes.push_back(std::move(mode));
  }
  return model;
}

}  // namespace shellspace
