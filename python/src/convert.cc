// numpy arrays, keyword arguments and summaries to and from the library's types (convert.h).
#include "convert.h"

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>

namespace shellspace {
namespace python {

namespace {

std::string ShapeText(const py::array& array) {
  std::string text = "(";
  for (py::ssize_t i = 0; i < array.ndim(); ++i) text += (i ? ", " : "") + std::to_string(array.shape(i));
  return text + (array.ndim() == 1 ? ",)" : ")");
}

std::string DtypeText(const py::array& array) { return py::str(array.dtype()).cast<std::string>(); }

// `object` as a numpy array (lists and other array-likes converted), or Error naming it.
py::array AsArray(const py::handle& object, const std::string& name, const std::string& expected) {
  py::array array = py::array::ensure(object);
  if (!array) throw Error(name + ": expected " + expected + ", got " + py::str(py::type::of(object)).cast<std::string>());
  return array;
}

}  // namespace

Positions ToPositions(const py::handle& object, const std::string& name) {
  const py::array array = AsArray(object, name, "an n x 3 float64 array");
  if (array.ndim() != 2 || array.shape(1) != 3)
    throw Error(name + ": expected an n x 3 array, got shape " + ShapeText(array));
  if (array.dtype().kind() != 'f' || array.itemsize() > 8)
    throw Error(name + ": expected float64 coordinates, got dtype " + DtypeText(array));
  // float64 is read in place (any strides); float32 and float16 are widened exactly.
  const auto values = py::array_t<double, py::array::forcecast>::ensure(array);
  const auto view = values.unchecked<2>();
  Positions positions(view.shape(0), 3);
  for (py::ssize_t i = 0; i < view.shape(0); ++i)
    for (int c = 0; c < 3; ++c) {
      const double x = view(i, c);
      if (!std::isfinite(x)) throw Error(name + ": non-finite coordinate at vertex " + std::to_string(i));
      positions(i, c) = x;
    }
  return positions;
}

Faces ToFaces(const py::handle& object) {
  const py::array array = AsArray(object, "F", "an m x 3 integer array");
  if (array.ndim() != 2 || array.shape(1) != 3)
    throw Error("F: expected an m x 3 array of vertex indices, got shape " + ShapeText(array));
  const char kind = array.dtype().kind();
  if (kind != 'i' && kind != 'u') throw Error("F: expected integer vertex indices, got dtype " + DtypeText(array));
  Faces faces(array.shape(0), 3);
  auto fill = [&](auto typed) {
    const auto view = typed.template unchecked<2>();
    for (py::ssize_t i = 0; i < view.shape(0); ++i)
      for (int c = 0; c < 3; ++c) {
        const auto index = view(i, c);
        if (index < 0 || static_cast<unsigned long long>(index) > static_cast<unsigned long long>(std::numeric_limits<int>::max()))
          throw Error("F: face " + std::to_string(i) + " has vertex index " + std::to_string(index) + " out of range");
        faces(i, c) = static_cast<int>(index);
      }
  };
  if (kind == 'u') fill(py::array_t<unsigned long long, py::array::forcecast>::ensure(array));
  else fill(py::array_t<long long, py::array::forcecast>::ensure(array));
  return faces;
}

py::array_t<double> ToArray(const Positions& positions) {
  py::array_t<double> array({static_cast<py::ssize_t>(positions.rows()), py::ssize_t{3}});
  std::memcpy(array.mutable_data(), positions.data(), sizeof(double) * positions.size());
  return array;
}

py::array_t<int> ToArray(const Faces& faces) {
  py::array_t<int> array({static_cast<py::ssize_t>(faces.rows()), py::ssize_t{3}});
  std::memcpy(array.mutable_data(), faces.data(), sizeof(int) * faces.size());
  return array;
}

py::array_t<double> ToArray(const Eigen::VectorXd& vector) {
  py::array_t<double> array(static_cast<py::ssize_t>(vector.size()));
  std::memcpy(array.mutable_data(), vector.data(), sizeof(double) * vector.size());
  return array;
}

py::list ToList(const std::vector<Positions>& path) {
  py::list list;
  for (const Positions& shape : path) list.append(ToArray(shape));
  return list;
}

Topology ToTopology(const py::handle& faces, int num_vertices) {
  return Topology::FromFaces(ToFaces(faces), num_vertices);
}

Positions ToShape(const py::handle& array, const std::string& name, const Topology& topology) {
  Positions positions = ToPositions(array, name);
  if (positions.rows() != topology.num_vertices)
    throw Error(name + ": " + std::to_string(positions.rows()) + " vertices, but the first shape has " +
                std::to_string(topology.num_vertices) + " (one connectivity F for all shapes)");
  return positions;
}

std::vector<Positions> ToShapes(const py::handle& sequence, const std::string& name, const Topology& topology) {
  if (!py::isinstance<py::iterable>(sequence) || py::isinstance<py::str>(sequence))
    throw Error(name + ": expected a sequence of n x 3 arrays");
  std::vector<Positions> shapes;
  for (const py::handle& item : sequence)
    shapes.push_back(ToShape(item, name + "[" + std::to_string(shapes.size()) + "]", topology));
  return shapes;
}

Material ToMaterial(double mu, double lambda, const std::optional<double>& bending_weight,
                    const std::optional<double>& thickness, const std::string& terms, bool allow_bending_only) {
  if (bending_weight && thickness) throw Error("give bending_weight or thickness, not both");
  if (thickness && !(*thickness >= 0.0)) throw Error("thickness must be >= 0");
  Material material = thickness ? Material::FromThickness(*thickness, mu, lambda) : Material();
  material.mu = mu;
  material.lambda = lambda;
  if (bending_weight) material.bending_weight = *bending_weight;
  material.Validate();
  if (terms == "membrane") {
    material.bending_weight = 0.0;
  } else if (terms == "bending") {
    if (!allow_bending_only)
      throw Error("terms: 'bending' alone leaves in-plane motions without stiffness; use 'both' or 'membrane'");
  } else if (terms != "both") {
    throw Error("terms: expected both, membrane" + std::string(allow_bending_only ? " or bending" : "") + ", got '" +
                terms + "'");
  }
  return material;
}

int ToLevels(const py::handle& levels) {
  // str() of a bool or a float ("True", "2.0") is not an integer, so these are refused
  // as the tool refuses the same text.
  return ParseLevels(py::str(levels), "levels");
}

py::object LevelsValue(int levels) {
  if (levels == InterpolationOptions::kAutomaticLevels) return py::str("auto");
  return py::int_(levels);
}

std::string LevelsDoc(int levels) {
  return "    levels: mesh levels of a multiresolution solve, an integer in [1, " + std::to_string(kMaxLevels) +
         "] (1: the\n"
         "        input mesh alone) or 'auto': 1 below " +
         std::to_string(InterpolationOptions::kMultiresolutionMinVertices) +
         " vertices, else one more per fourfold size\n"
         "        (default " + py::cast<std::string>(py::repr(LevelsValue(levels))) + "; shellspace/interpolation.h).\n";
}

std::vector<bool> ToFixedMask(const py::handle& fixed, int num_vertices) {
  if (fixed.is_none()) return {};
  const std::string expected = "an index array or a boolean mask of " + std::to_string(num_vertices) + " entries";
  const py::array array = AsArray(fixed, "fixed", expected);
  if (array.ndim() != 1) throw Error("fixed: expected " + expected + ", got shape " + ShapeText(array));
  std::vector<bool> mask(num_vertices, false);
  const char kind = array.dtype().kind();
  if (kind == 'b') {
    if (array.shape(0) != num_vertices)
      throw Error("fixed: a boolean mask needs " + std::to_string(num_vertices) + " entries, got " +
                  std::to_string(array.shape(0)));
    const auto view = py::array_t<bool, py::array::forcecast>::ensure(array).unchecked<1>();
    for (int v = 0; v < num_vertices; ++v) mask[v] = view(v);
  } else if (kind == 'i' || kind == 'u' || array.shape(0) == 0) {
    const auto view = py::array_t<long long, py::array::forcecast>::ensure(array).unchecked<1>();
    for (py::ssize_t i = 0; i < view.shape(0); ++i) {
      if (view(i) < 0 || view(i) >= num_vertices)
        throw Error("fixed: vertex index " + std::to_string(view(i)) + " out of range [0, " +
                    std::to_string(num_vertices) + ")");
      mask[view(i)] = true;
    }
  } else {
    throw Error("fixed: expected " + expected + ", got dtype " + DtypeText(array));
  }
  return mask;
}

py::object ToPython(const nlohmann::json& value) {
  switch (value.type()) {
    case nlohmann::json::value_t::null: return py::none();
    case nlohmann::json::value_t::boolean: return py::bool_(value.get<bool>());
    case nlohmann::json::value_t::number_integer: return py::int_(value.get<long long>());
    case nlohmann::json::value_t::number_unsigned: return py::int_(value.get<unsigned long long>());
    case nlohmann::json::value_t::number_float: return py::float_(value.get<double>());
    case nlohmann::json::value_t::string: return py::str(value.get<std::string>());
    case nlohmann::json::value_t::array: {
      py::list list;
      for (const nlohmann::json& item : value) list.append(ToPython(item));
      return std::move(list);
    }
    case nlohmann::json::value_t::object: {
      py::dict dict;
      for (const auto& [key, item] : value.items()) dict[py::str(key)] = ToPython(item);
      return std::move(dict);
    }
    default: throw Error("summary: a value of unsupported JSON type");
  }
}

std::function<void(const std::string&)> ProgressHook(const py::object& progress) {
  // A borrowed pointer: the hook is copied and destroyed inside the solve without the
  // GIL, and the caller's reference keeps the callable alive for the call.
  PyObject* callable = progress.is_none() ? nullptr : progress.ptr();
  return [callable](const std::string& line) {
    py::gil_scoped_acquire gil;
    if (callable) {
      try {
        py::handle{callable}(line);
      } catch (py::error_already_set& e) {
        e.restore();
        throw StopSolve{};
      }
    }
    if (PyErr_CheckSignals() != 0) throw StopSolve{};
  };
}

struct Watcher::State {
  std::mutex mutex;
  std::condition_variable wake;
  std::deque<std::string> lines;
  bool done = false;
  std::atomic<bool> cancelled{false};
  std::exception_ptr error;
};

Watcher::Watcher(const py::object& progress)
    : callable_(progress.is_none() ? nullptr : progress.ptr()), state_(std::make_shared<State>()) {}

std::function<bool()> Watcher::Cancelled() const {
  return [state = state_] { return state->cancelled.load(); };
}

std::function<void(const std::string&)> Watcher::Post() const {
  if (!callable_) return nullptr;
  return [state = state_](const std::string& line) {
    std::lock_guard<std::mutex> lock(state->mutex);
    state->lines.push_back(line);
    state->wake.notify_all();
  };
}

void Watcher::Run(const std::function<void()>& work) {
  std::shared_ptr<State> state = state_;
  std::thread thread([state, &work] {
    try {
      work();
    } catch (...) {
      state->error = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(state->mutex);
    state->done = true;
    state->wake.notify_all();
  });
  bool python_error = false;
  for (bool done = false; !done;) {
    std::deque<std::string> lines;
    {
      py::gil_scoped_release release;
      std::unique_lock<std::mutex> lock(state->mutex);
      state->wake.wait_for(lock, std::chrono::milliseconds(50), [&] { return state->done || !state->lines.empty(); });
      lines.swap(state->lines);
      done = state->done;
    }
    if (python_error) continue;
    for (const std::string& line : lines) {
      try {
        py::handle{callable_}(line);
      } catch (py::error_already_set& e) {
        e.restore();
        python_error = true;
        break;
      }
    }
    if (!python_error && PyErr_CheckSignals() != 0) python_error = true;
    if (python_error) state->cancelled = true;
  }
  thread.join();
  if (python_error) throw py::error_already_set();
  if (state->error) std::rethrow_exception(state->error);
}

std::string MaterialDoc(bool bending_only_allowed) {
  const Material d;
  return "    mu, lambda_: the membrane's Lame-type weights (> 0; default " + NumberDoc(d.mu) + ", " +
         NumberDoc(d.lambda) + ").\n"
         "    bending_weight: eta (>= 0, units length^2; default " + NumberDoc(d.bending_weight) + ").\n"
         "    thickness: delta instead of eta, eta = delta^2 (not with bending_weight).\n"
         "    terms: 'both', 'membrane' (eta = 0)" +
         std::string(bending_only_allowed ? " or 'bending' (eta * W_bend only)" : "") + "; default 'both'.\n";
}

std::string NumberDoc(double value) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.17g", value);
  // The shortest text that reads back as `value`.
  for (int digits = 1; digits <= 17; ++digits) {
    char shorter[32];
    std::snprintf(shorter, sizeof(shorter), "%.*g", digits, value);
    if (std::strtod(shorter, nullptr) == value) return shorter;
  }
  return text;
}

}  // namespace python
}  // namespace shellspace
