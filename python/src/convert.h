// The Python module's conversions: numpy arrays to and from the library's types
// (checked: shapes, dtypes, finiteness, one connectivity), keyword arguments to the
// options structs (materials, fixed vertices, names of enum values), summaries to
// dicts, and running a solve with the GIL released and Ctrl-C honoured.
#ifndef SHELLSPACE_PYTHON_SRC_CONVERT_H_
#define SHELLSPACE_PYTHON_SRC_CONVERT_H_

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "shellspace/material.h"
#include "shellspace/names.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {
namespace python {

namespace py = pybind11;

// Vertex positions from any n x 3 array of floats (any strides or order; float32 is
// widened exactly). Throws Error("NAME: ...") for another shape or dtype and for a
// non-finite coordinate.
Positions ToPositions(const py::handle& array, const std::string& name);
// Faces from any m x 3 array of integers (int32, int64, unsigned; any strides),
// every index within int's range. Throws Error("F: ...") otherwise.
Faces ToFaces(const py::handle& array);
// A new m x 3 float64 array (C order) holding `positions`.
py::array_t<double> ToArray(const Positions& positions);
py::array_t<int> ToArray(const Faces& faces);
py::list ToList(const std::vector<Positions>& path);
py::array_t<double> ToArray(const Eigen::VectorXd& vector);

// The validated topology of faces F with the vertex count of the first shape.
Topology ToTopology(const py::handle& faces, int num_vertices);
// `array` as positions of `topology`'s vertices (the same vertex count).
Positions ToShape(const py::handle& array, const std::string& name, const Topology& topology);
// A sequence of shapes of `topology` (a list, or an array of k x n x 3).
std::vector<Positions> ToShapes(const py::handle& sequence, const std::string& name, const Topology& topology);

// The material of mu, lambda and eta (or thickness delta, eta = delta^2); defaults
// Material()'s. `terms`: "both", "membrane" (eta = 0) or, with `allow_bending_only`,
// "bending".
Material ToMaterial(double mu, double lambda, const std::optional<double>& bending_weight,
                    const std::optional<double>& thickness, const std::string& terms, bool allow_bending_only);

// The fixed vertices: None (none), an index array or a boolean mask of n entries.
std::vector<bool> ToFixedMask(const py::handle& fixed, int num_vertices);

// InterpolationOptions::levels from levels= "auto" or an integer (as the tool's --levels,
// names.h ParseLevels): Error("levels: ...") for anything else.
int ToLevels(const py::handle& levels);
// The Python value of `levels`: 'auto' for kAutomaticLevels, else the integer.
py::object LevelsValue(int levels);
// The argument's description for the docstrings, its default `levels`.
std::string LevelsDoc(int levels);

// The value named `name` (names.h), or Error("WHAT: expected a, b or c, got 'x'").
template <typename Enum>
Enum ToEnum(const std::string& name, const std::string& what) {
  return ParseName<Enum>(name, what);
}

// A summary (io/summary_json.h) as a dict of Python values.
py::object ToPython(const nlohmann::json& value);

// Thrown by the progress hook to stop a solve: the Python error (KeyboardInterrupt, or
// what the user's progress callable raised) is set and is raised when the solve has
// unwound.
struct StopSolve {};

// The progress hook of a solve: calls the user's callable (if any) with each line and
// checks for signals, with the GIL held; throws StopSolve when either raised.
std::function<void(const std::string&)> ProgressHook(const py::object& progress);

// Runs `solve` with the GIL released; a StopSolve from its progress hook raises the
// pending Python error instead.
template <typename Solve>
auto Released(Solve&& solve) -> decltype(solve()) {
  try {
    py::gil_scoped_release release;
    return solve();
  } catch (const StopSolve&) {
    throw py::error_already_set();
  }
}

// Runs a computation of worker threads (distances, pga) on a thread of its own while
// the calling thread, without the GIL, waits and every 50 ms, with the GIL, hands the
// lines the computation posted to the user's progress callable and checks for signals:
// a KeyboardInterrupt (or an exception of the callable) sets the computation's
// cancellation flag, which its workers read (they cannot take the GIL themselves); once
// it has stopped, the Python error is raised.
class Watcher {
 public:
  explicit Watcher(const py::object& progress);
  // The computation's `cancelled` predicate and progress sink (any thread).
  std::function<bool()> Cancelled() const;
  std::function<void(const std::string&)> Post() const;
  // Runs work() as above; rethrows its exception unless a Python error came first.
  void Run(const std::function<void()>& work);

 private:
  struct State;
  PyObject* callable_;  // borrowed, as ProgressHook's
  std::shared_ptr<State> state_;
};

// The keyword arguments every function with a material takes, in order.
#define SHELLSPACE_MATERIAL_ARGS                                                                            \
  py::arg("mu") = Material().mu, py::arg("lambda_") = Material().lambda, py::arg("bending_weight") = py::none(), \
      py::arg("thickness") = py::none(), py::arg("terms") = "both"

// Their description for the docstrings.
std::string MaterialDoc(bool bending_only_allowed = false);
// "a, b or c" of an enum's names, for the docstrings.
template <typename Enum>
std::string NamesDoc() {
  std::string text;
  const std::vector<std::string> names = Names<Enum>();
  for (std::size_t i = 0; i < names.size(); ++i)
    text += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + ("'" + names[i] + "'");
  return text;
}
// A number as the docstrings show it (%.17g trimmed: 1e-10, 0.001, 300).
std::string NumberDoc(double value);

// The registrations, one per topic.
void RegisterMeshes(py::module_& m);      // read_mesh, write_mesh
void RegisterEnergy(py::module_& m);      // energy, gradients, dissipation
void RegisterGeodesics(py::module_& m);   // interpolate, extrapolate, exp, log
void RegisterTransport(py::module_& m);   // transport, combine, holonomy, triangle
void RegisterCollections(py::module_& m); // modes, mean
void RegisterPga(py::module_& m);         // distances, pga, project
void RegisterSpline(py::module_& m);      // spline

}  // namespace python
}  // namespace shellspace

#endif  // SHELLSPACE_PYTHON_SRC_CONVERT_H_
