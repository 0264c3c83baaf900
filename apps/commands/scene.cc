#include "commands/scene.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>

#include "shellspace/input_files.h"
#include "shellspace/mesh_io.h"
#include "shellspace/path_io.h"
#include "io/file_io.h"
#include "shellspace/vertex_selection.h"

namespace shellspace {
namespace cli {
namespace {

std::string Show(const nlohmann::json& value) {
  std::string text = value.dump();
  return text.size() > 40 ? text.substr(0, 37) + "..." : text;
}

std::string Shortest(double x) {
  std::ostringstream out;
  out.precision(17);
  out << x;
  return out.str();
}

}  // namespace

SceneReader::SceneReader(const nlohmann::json& value, std::string file, std::string path, std::string base_dir)
    : value_(value), file_(std::move(file)), path_(std::move(path)), base_dir_(std::move(base_dir)) {
  if (!value_.is_object()) throw Error(Where() + ": expected an object, got " + Show(value_));
}

std::string SceneReader::KeyPath(const std::string& key) const {
  if (key.empty()) return path_.empty() ? "(top level)" : path_;
  return path_.empty() ? key : path_ + "." + key;
}

std::string SceneReader::Where(const std::string& key) const { return file_ + ": " + KeyPath(key); }

void SceneReader::Fail(const std::string& key, const std::string& message) const {
  throw Error(Where(key) + ": " + message);
}

bool SceneReader::Has(const std::string& key) const { return value_.contains(key); }

const nlohmann::json* SceneReader::Get(const std::string& key, nlohmann::json::value_t type, const char* type_name) {
  read_.push_back(key);
  if (!value_.contains(key)) return nullptr;
  const nlohmann::json& v = value_.at(key);
  const bool ok = type == nlohmann::json::value_t::number_float ? v.is_number()
                  : type == nlohmann::json::value_t::number_integer
                      ? (v.is_number_integer() || (v.is_number_float() && std::floor(v.get<double>()) == v.get<double>()))
                      : v.type() == type;
  if (!ok) Fail(key, std::string("expected ") + type_name + ", got " + Show(v));
  return &v;
}

void SceneReader::Number(const std::string& key, double* value, double min, double max, bool exclusive_min) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::number_float, "a number");
  if (!v) return;
  const double x = v->get<double>();
  if (!std::isfinite(x) || x < min || x > max || (exclusive_min && x <= min)) {
    std::string range = exclusive_min ? "> " + Shortest(min) : std::isfinite(min) ? ">= " + Shortest(min) : "";
    if (std::isfinite(max)) range += (range.empty() ? "<= " : " and <= ") + Shortest(max);
    Fail(key, "must be " + (range.empty() ? std::string("finite") : range) + ", got " + Show(*v));
  }
  *value = x;
}

bool SceneReader::IsAuto(const std::string& key, const char* type_name) {
  if (!Has(key) || !value_.at(key).is_string()) return false;
  read_.push_back(key);
  if (value_.at(key).get<std::string>() != "auto")
    Fail(key, std::string("expected ") + type_name + " or \"auto\", got " + Show(value_.at(key)));
  return true;
}

void SceneReader::NumberOrAuto(const std::string& key, std::optional<double>* value, double min, double max,
                               bool exclusive_min) {
  if (IsAuto(key, "a number")) return value->reset();
  double x = value->value_or(0.0);
  const bool present = Has(key);
  Number(key, &x, min, max, exclusive_min);
  if (present) *value = x;
}

void SceneReader::IntegerOrAuto(const std::string& key, std::optional<int>* value, int min, int max) {
  if (IsAuto(key, "an integer")) return value->reset();
  int x = value->value_or(min);
  const bool present = Has(key);
  Integer(key, &x, min, max);
  if (present) *value = x;
}

void SceneReader::Integer(const std::string& key, int* value, int min, int max) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::number_integer, "an integer");
  if (!v) return;
  const double x = v->get<double>();
  if (x < min || x > max)
    Fail(key, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + Show(*v));
  *value = static_cast<int>(x);
}

void SceneReader::Bool(const std::string& key, bool* value) {
  if (const nlohmann::json* v = Get(key, nlohmann::json::value_t::boolean, "true or false")) *value = v->get<bool>();
}

void SceneReader::String(const std::string& key, std::string* value) {
  if (const nlohmann::json* v = Get(key, nlohmann::json::value_t::string, "a string")) *value = v->get<std::string>();
}

void SceneReader::Choice(const std::string& key, std::string* value, const std::vector<std::string>& choices) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::string, "a string");
  if (!v) return;
  const std::string s = v->get<std::string>();
  if (std::find(choices.begin(), choices.end(), s) == choices.end()) {
    std::string list;
    for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
    Fail(key, "'" + s + "' is not one of " + list);
  }
  *value = s;
}

void SceneReader::FilePath(const std::string& key, std::string* value) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::string, "a file name");
  if (!v) return;
  const std::filesystem::path p = v->get<std::string>();
  if (p.empty()) Fail(key, "empty file name");
  *value = p.is_absolute() ? p.string() : (std::filesystem::path(base_dir_) / p).lexically_normal().string();
}

void SceneReader::FilePaths(const std::string& key, std::vector<std::string>* value) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::array, "an array of file names");
  if (!v) return;
  value->clear();
  for (size_t i = 0; i < v->size(); ++i) {
    SceneReader item(nlohmann::json{{"file", (*v)[i]}}, file_, KeyPath(key) + "[" + std::to_string(i) + "]", base_dir_);
    std::string path;
    if (!(*v)[i].is_string()) Fail(key + "[" + std::to_string(i) + "]", "expected a file name, got " + Show((*v)[i]));
    item.FilePath("file", &path);
    value->push_back(path);
  }
}

void SceneReader::Integers(const std::string& key, std::vector<int>* value, int min, int max) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::array, "an array of integers");
  if (!v) return;
  value->clear();
  for (size_t i = 0; i < v->size(); ++i) {
    const std::string item = key + "[" + std::to_string(i) + "]";
    const nlohmann::json& x = (*v)[i];
    if (!x.is_number_integer()) Fail(item, "expected an integer, got " + Show(x));
    if (x.get<long long>() < min || x.get<long long>() > max)
      Fail(item, "must be in [" + std::to_string(min) + ", " + std::to_string(max) + "], got " + Show(x));
    value->push_back(x.get<int>());
  }
}

void SceneReader::Numbers(const std::string& key, std::vector<double>* value, size_t size) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::array, "an array of numbers");
  if (!v) return;
  if (v->size() != size) Fail(key, "expected " + std::to_string(size) + " numbers, got " + std::to_string(v->size()));
  ReadNumbers(key, *v, value);
}

void SceneReader::NumberList(const std::string& key, std::vector<double>* value, size_t min_size) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::array, "an array of numbers");
  if (!v) return;
  if (v->size() < min_size)
    Fail(key, "expected at least " + std::to_string(min_size) + " numbers, got " + std::to_string(v->size()));
  ReadNumbers(key, *v, value);
}

void SceneReader::ReadNumbers(const std::string& key, const nlohmann::json& v, std::vector<double>* value) const {
  value->clear();
  for (size_t i = 0; i < v.size(); ++i) {
    if (!v[i].is_number() || !std::isfinite(v[i].get<double>()))
      Fail(key + "[" + std::to_string(i) + "]", "expected a finite number, got " + Show(v[i]));
    value->push_back(v[i].get<double>());
  }
}

SceneReader SceneReader::Object(const std::string& key) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::object, "an object");
  return SceneReader(v ? *v : nlohmann::json::object(), file_, KeyPath(key), base_dir_);
}

std::vector<SceneReader> SceneReader::Objects(const std::string& key) {
  const nlohmann::json* v = Get(key, nlohmann::json::value_t::array, "an array of objects");
  std::vector<SceneReader> items;
  if (!v) return items;
  for (size_t i = 0; i < v->size(); ++i) {
    const std::string path = KeyPath(key) + "[" + std::to_string(i) + "]";
    if (!(*v)[i].is_object()) throw Error(file_ + ": " + path + ": expected an object, got " + Show((*v)[i]));
    items.emplace_back((*v)[i], file_, path, base_dir_);
  }
  return items;
}

void SceneReader::Finish() const {
  for (const auto& item : value_.items())
    if (std::find(read_.begin(), read_.end(), item.key()) == read_.end())
      Fail(item.key(), "unknown key (see docs/scenes.md)");
}

SceneReader OpenScene(const std::string& file) {
  std::string text;
  try {
    text = internal::ReadInputFile(file, /*allow_standard_input=*/true);
  } catch (const Error& e) {
    throw Error(file + ": cannot open scene file (" + internal::ReasonOf(e, file) + ")");
  }
  if (file == "-") return ParseScene(text, "standard input", ".");
  const std::string base = std::filesystem::path(file).parent_path().string();
  return ParseScene(text, file, base.empty() ? "." : base);
}

SceneReader ParseScene(const std::string& text, const std::string& file, const std::string& base_dir) {
  nlohmann::json scene;
  // A scene nests a few levels; far deeper input (fuzzing: 1e5 levels) would overflow
  // the stack in the recursive dump and comparison of nlohmann::json.
  constexpr int kMaxDepth = 64;
  const nlohmann::json::parser_callback_t limit_depth = [file](int depth, nlohmann::json::parse_event_t,
                                                                nlohmann::json&) {
    if (depth > kMaxDepth) throw Error(file + ": JSON nested deeper than " + std::to_string(kMaxDepth) + " levels");
    return true;
  };
  try {
    scene = nlohmann::json::parse(text, limit_depth);
  } catch (const nlohmann::json::parse_error& e) {
    // e.what(): "[json.exception.parse_error.101] parse error at line 3, column 7: ..."
    std::string message = e.what();
    const size_t at = message.find("parse error");
    throw Error(file + ": JSON syntax error: " + (at == std::string::npos ? message : message.substr(at)));
  } catch (const nlohmann::json::exception& e) {
    // out_of_range.406: a number beyond double (1e999).
    std::string message = e.what();
    const size_t at = message.find("] ");
    throw Error(file + ": JSON error: " + (at == std::string::npos ? message : message.substr(at + 2)));
  }
  if (!scene.is_object()) throw Error(file + ": a scene is a JSON object, got " + Show(scene));
  return SceneReader(scene, file, "", base_dir);
}

void SaveScene(const std::string& file, const nlohmann::json& scene) {
  internal::WriteTextFileAtomically(file, scene.dump(2) + "\n");
}

std::string AbsolutePath(const std::string& path) {
  return std::filesystem::absolute(std::filesystem::path(path)).lexically_normal().string();
}

// ---------------------------------------------------------------- selections

bool VertexSelection::empty() const {
  return indices.empty() && files.empty() && !boundary && loops_through.empty() && rings.empty() && boxes.empty();
}

namespace {

void AddSelection(const VertexSelection& s, const Topology& topology, const Positions& first, const std::string& where,
                  std::vector<bool>* mask) {
  const int m = topology.num_vertices;
  auto add = [&](const std::vector<int>& vertices) {
    for (int v : vertices) (*mask)[v] = true;
  };
  for (int v : s.indices) {
    if (v < 0 || v >= m)
      throw Error(where + ".indices: vertex " + std::to_string(v) + " out of range [0, " + std::to_string(m) + ")");
    (*mask)[v] = true;
  }
  for (const std::string& file : s.files) add(ReadVertexIndexFile(file, m));
  if (s.boundary) {
    if (topology.boundary_loops.empty()) throw Error(where + ".boundary: the mesh has no boundary");
    add(BoundaryVertices(topology));
  }
  for (int v : s.loops_through) {
    if (v < 0 || v >= m)
      throw Error(where + ".boundary_loops: vertex " + std::to_string(v) + " out of range [0, " + std::to_string(m) + ")");
    try {
      add(BoundaryVertices(topology, v));
    } catch (const Error& e) {
      throw Error(where + ".boundary_loops: " + e.what());
    }
  }
  for (const auto& [vertex, n] : s.rings) {
    try {
      add(VertexRing(topology, vertex, n));
    } catch (const Error& e) {
      throw Error(where + ".rings: " + e.what());
    }
  }
  for (const auto& box : s.boxes)
    add(VerticesInBox(first, Eigen::Vector3d(box[0], box[1], box[2]), Eigen::Vector3d(box[3], box[4], box[5])));
}

}  // namespace

std::vector<bool> ResolveFixedMask(const FixedSettings& settings, const Topology& topology, const Positions& first,
                                   const std::string& where, bool require_free) {
  if (!settings.any()) return {};
  const int m = topology.num_vertices;
  std::vector<bool> fixed(m, false);
  AddSelection(settings.fixed, topology, first, where + ": fixed", &fixed);
  if (settings.restrict_to_free) {
    std::vector<bool> free(m, false);
    AddSelection(settings.free, topology, first, where + ": free", &free);
    for (int v = 0; v < m; ++v) fixed[v] = fixed[v] || !free[v];
  }
  if (require_free && std::find(fixed.begin(), fixed.end(), false) == fixed.end())
    throw Error(where + ": fixed: every vertex is fixed, nothing is left free to solve for (empty free set)");
  return fixed;
}

void AddFixedFlags(CLI::App* command, FixedSettings* settings, const std::string& fixed_help) {
  command->add_option_function<std::string>(
      "--fixed", [settings](const std::string& file) { settings->fixed.files.push_back(file); }, fixed_help);
  command->add_flag_callback("--fixed-boundary", [settings]() { settings->fixed.boundary = true; },
                             "also fix every boundary vertex");
  command->add_option_function<std::vector<int>>(
              "--fixed-ring",
              [settings](const std::vector<int>& vn) { settings->fixed.rings.push_back({vn[0], vn[1]}); },
              "also fix the vertices within N edges of vertex V")
      ->type_name("V N")
      ->expected(2);
  command->add_option_function<std::vector<int>>(
              "--free-ring",
              [settings](const std::vector<int>& vn) {
                settings->restrict_to_free = true;
                settings->free.rings.push_back({vn[0], vn[1]});
              },
              "only the vertices within N edges of vertex V are free (all others fixed)")
      ->type_name("V N")
      ->expected(2);
  command->add_option_function<std::vector<double>>(
              "--free-box",
              [settings](const std::vector<double>& b) {
                settings->restrict_to_free = true;
                settings->free.boxes.push_back({b[0], b[1], b[2], b[3], b[4], b[5]});
              },
              "only the vertices of the first shape inside the box are free (all others fixed)")
      ->type_name("X0 Y0 Z0 X1 Y1 Z1")
      ->expected(6);
}

// ---------------------------------------------------------------- terms, material

Terms ParseTerms(const std::string& name) {
  if (name == "both") return Terms::kBoth;
  if (name == "membrane") return Terms::kMembrane;
  if (name == "bending") return Terms::kBending;
  throw Error("terms: '" + name + "' is not one of both, membrane, bending");
}

std::string TermsName(Terms terms) {
  return terms == Terms::kBoth ? "both" : terms == Terms::kMembrane ? "membrane" : "bending";
}

Material EffectiveMaterial(const MaterialOptions& options, Terms terms, bool allow_bending_only,
                           const std::string& where) {
  Material material = options.ToMaterial();
  if (terms == Terms::kMembrane) material.bending_weight = 0.0;
  if (terms == Terms::kBending && !allow_bending_only)
    throw Error(where + ": terms: 'bending' alone leaves in-plane motions without stiffness; use 'both' or 'membrane'");
  return material;
}

// ---------------------------------------------------------------- shared sections

void CheckSceneFile(const SceneReader& scene, const std::string& key, const std::string& path) {
  try {
    CheckInputFile(path);
  } catch (const Error& e) {
    scene.Fail(key, path + ": " + internal::ReasonOf(e, path));
  }
}

void ReadShapes(SceneReader& scene, std::vector<std::string>* shapes, size_t count) {
  if (!scene.Has("shapes")) scene.Fail("shapes", "missing (the " + std::to_string(count) + " input meshes)");
  scene.FilePaths("shapes", shapes);
  if (count != kAnyNumberOfShapes && shapes->size() != count)
    scene.Fail("shapes", "expected " + std::to_string(count) + " mesh files, got " + std::to_string(shapes->size()));
  for (size_t i = 0; i < shapes->size(); ++i) CheckSceneFile(scene, "shapes[" + std::to_string(i) + "]", (*shapes)[i]);
}

void WriteShapes(const std::vector<std::string>& shapes, nlohmann::json* scene) {
  nlohmann::json list = nlohmann::json::array();
  for (const std::string& s : shapes) list.push_back(AbsolutePath(s));
  (*scene)["shapes"] = list;
}

void ReadCollection(SceneReader& scene, CollectionInputs* inputs) {
  if (!scene.Has("shapes") && !scene.Has("list"))
    scene.Fail("shapes", "missing (the input meshes, or a shape list file in \"list\")");
  if (scene.Has("shapes")) ReadShapes(scene, &inputs->shapes, kAnyNumberOfShapes);
  scene.FilePath("list", &inputs->list);
  if (inputs->list.empty()) return;
  CheckSceneFile(scene, "list", inputs->list);
  try {
    ReadShapeList(inputs->list);  // and every file it names
  } catch (const Error& e) {
    scene.Fail("list", e.what());
  }
}

void WriteCollection(const CollectionInputs& inputs, nlohmann::json* scene) {
  if (!inputs.shapes.empty()) WriteShapes(inputs.shapes, scene);
  if (!inputs.list.empty()) (*scene)["list"] = AbsolutePath(inputs.list);
}

void ReadMaterial(SceneReader& scene, MaterialOptions* material, std::string* terms) {
  SceneReader m = scene.Object("material");
  m.Number("mu", &material->mu, 0.0, std::numeric_limits<double>::infinity(), true);
  m.Number("lambda", &material->lambda, 0.0, std::numeric_limits<double>::infinity(), true);
  if (m.Has("bending_weight") && m.Has("thickness"))
    m.Fail("thickness", "give bending_weight or thickness (eta = thickness^2), not both");
  double value = 0.0;
  if (m.Has("bending_weight")) m.Number("bending_weight", &value, 0.0), material->bending_weight = value;
  else m.Number("bending_weight", &value);  // marks the key as known
  if (m.Has("thickness")) m.Number("thickness", &value, 0.0), material->thickness = value;
  else m.Number("thickness", &value);
  m.Finish();
  scene.Choice("terms", terms, {"both", "membrane", "bending"});
}

void WriteMaterial(const MaterialOptions& material, const std::string& terms, nlohmann::json* scene) {
  nlohmann::json m = {{"mu", material.mu}, {"lambda", material.lambda}};
  if (material.bending_weight) m["bending_weight"] = *material.bending_weight;
  if (material.thickness) m["thickness"] = *material.thickness;
  (*scene)["material"] = m;
  (*scene)["terms"] = terms;
}

namespace {

void ReadSelection(SceneReader s, VertexSelection* selection, bool* given) {
  if (given) *given = true;
  s.Integers("indices", &selection->indices, 0, std::numeric_limits<int>::max());
  s.FilePaths("files", &selection->files);
  for (size_t i = 0; i < selection->files.size(); ++i)
    CheckSceneFile(s, "files[" + std::to_string(i) + "]", selection->files[i]);
  s.Bool("boundary", &selection->boundary);
  s.Integers("boundary_loops", &selection->loops_through, 0, std::numeric_limits<int>::max());
  for (SceneReader ring : s.Objects("rings")) {
    int vertex = -1, n = 1;
    if (!ring.Has("vertex")) ring.Fail("vertex", "missing");
    ring.Integer("vertex", &vertex, 0);
    ring.Integer("n", &n, 0, 1000000);
    ring.Finish();
    selection->rings.push_back({vertex, n});
  }
  for (SceneReader box : s.Objects("boxes")) {
    std::vector<double> lo, hi;
    if (!box.Has("min")) box.Fail("min", "missing");
    if (!box.Has("max")) box.Fail("max", "missing");
    box.Numbers("min", &lo, 3);
    box.Numbers("max", &hi, 3);
    box.Finish();
    for (int c = 0; c < 3; ++c)
      if (lo[c] > hi[c]) box.Fail("min", "min[" + std::to_string(c) + "] > max[" + std::to_string(c) + "]");
    selection->boxes.push_back({lo[0], lo[1], lo[2], hi[0], hi[1], hi[2]});
  }
  s.Finish();
}

nlohmann::json SelectionJson(const VertexSelection& s) {
  nlohmann::json j = nlohmann::json::object();
  if (!s.indices.empty()) j["indices"] = s.indices;
  if (!s.files.empty()) {
    j["files"] = nlohmann::json::array();
    for (const std::string& f : s.files) j["files"].push_back(AbsolutePath(f));
  }
  if (s.boundary) j["boundary"] = true;
  if (!s.loops_through.empty()) j["boundary_loops"] = s.loops_through;
  for (const auto& [vertex, n] : s.rings) j["rings"].push_back({{"vertex", vertex}, {"n", n}});
  for (const auto& b : s.boxes) j["boxes"].push_back({{"min", {b[0], b[1], b[2]}}, {"max", {b[3], b[4], b[5]}}});
  return j;
}

}  // namespace

void ReadFixed(SceneReader& scene, FixedSettings* fixed) {
  ReadSelection(scene.Object("fixed"), &fixed->fixed, nullptr);
  const bool has_free = scene.Has("free");
  SceneReader free = scene.Object("free");
  if (has_free) ReadSelection(free, &fixed->free, &fixed->restrict_to_free);
}

void WriteFixed(const FixedSettings& fixed, nlohmann::json* scene) {
  if (!fixed.fixed.empty()) (*scene)["fixed"] = SelectionJson(fixed.fixed);
  if (fixed.restrict_to_free) (*scene)["free"] = SelectionJson(fixed.free);
}

void ReadOutput(SceneReader& scene, OutputSettings* output, bool has_dir) {
  SceneReader o = scene.Object("output");
  if (has_dir) o.FilePath("dir", &output->dir);
  o.Bool("json", &output->json);
  o.Bool("quiet", &output->quiet);
  if (has_dir) o.Bool("keep_unconverged", &output->keep_unconverged);
  o.Finish();
}

void WriteOutput(const OutputSettings& output, nlohmann::json* scene) {
  nlohmann::json o = {{"json", output.json}, {"quiet", output.quiet}};
  if (!output.dir.empty()) o["dir"] = AbsolutePath(output.dir);
  if (output.keep_unconverged) o["keep_unconverged"] = true;
  (*scene)["output"] = o;
}

std::string ModelSizeLine(const ModelSize& modelled, const ModelSize& full) {
  auto pair = [](long long a, long long b) { return std::to_string(a) + " of " + std::to_string(b); };
  return pair(modelled.variables, full.variables) + " variables, " + pair(modelled.membrane_blocks, full.membrane_blocks) +
         " membrane and " + pair(modelled.bending_blocks, full.bending_blocks) + " bending blocks";
}

void OutputOverrides::ApplyTo(OutputSettings* output) const {
  if (!dir.empty()) output->dir = dir;
  output->json = output->json || json;
  output->quiet = output->quiet || quiet;
  output->keep_unconverged = output->keep_unconverged || keep_unconverged;
  output->resume = output->resume || resume;
}

}  // namespace cli
}  // namespace shellspace
