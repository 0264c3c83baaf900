// The key-frame spline: spline.
#include <utility>

#include "convert.h"
#include "io/summary_json.h"
#include "shellspace/accuracy.h"
#include "shellspace/spline.h"

namespace shellspace {
namespace python {

void RegisterSpline(py::module_& m) {
  const SplineOptions d;
  m.def(
      "spline",
      [](const py::object& shapes, const py::object& F, int steps_per_segment, const py::object& times, bool periodic,
         double mu, double lambda, std::optional<double> bending_weight, std::optional<double> thickness,
         const std::string& terms, const py::object& fixed, const std::string& accuracy, const std::string& hessian,
         const std::string& ordering, std::optional<double> tolerance, std::optional<double> absolute_tolerance,
         std::optional<int> max_iterations, int threads, bool reduce_model, const py::object& progress) {
        if (!py::isinstance<py::iterable>(shapes) || py::len(shapes) == 0)
          throw Error("spline: give the key frames");
        const Positions first = ToPositions(*py::iter(shapes), "shapes[0]");
        const Topology topology = ToTopology(F, static_cast<int>(first.rows()));
        std::vector<Positions> inputs = ToShapes(shapes, "shapes", topology);
        const int n = static_cast<int>(inputs.size());
        const Material material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
        // The key frames as `shellspace spline` places them (apps/commands/spline.cc).
        SplineKeyFrames keys;
        int K = 0;
        if (times.is_none()) {
          if (steps_per_segment < 1)
            throw Error("steps_per_segment: expected >= 1, got " + std::to_string(steps_per_segment));
          K = steps_per_segment * (periodic ? n : n - 1);
          keys = EvenlySpacedKeyFrames(std::move(inputs), steps_per_segment);
        } else {
          const std::vector<int> t = py::cast<std::vector<int>>(times);
          const int expected = periodic ? n + 1 : n;
          if (static_cast<int>(t.size()) != expected)
            throw Error("times: " + std::to_string(t.size()) + " times for " + std::to_string(n) + " key frames (" +
                        (periodic ? "a periodic spline takes one more, its period" : "one each") + ")");
          K = t.back();
          keys = {std::move(inputs), std::vector<int>(t.begin(), t.begin() + n)};
        }
        SplineOptions options;
        ApplyAccuracy(ToEnum<Accuracy>(accuracy, "accuracy"), &options);  // before the explicit settings
        options.periodic = periodic;
        options.fixed.mask = ToFixedMask(fixed, topology.num_vertices);
        options.hessian = ToEnum<HessianSource>(hessian, "hessian");
        options.ordering = ToEnum<FillOrdering>(ordering, "ordering");
        if (tolerance) options.relative_tolerance = *tolerance;
        if (absolute_tolerance) options.absolute_tolerance = *absolute_tolerance;
        if (max_iterations) options.max_iterations = *max_iterations;
        if (threads < 1) throw Error("threads: expected >= 1, got " + std::to_string(threads));
        options.num_threads = threads;
        options.reduce_model = reduce_model;
        options.progress = ProgressHook(progress);
        SplineReport report;
        const Path path = Released([&] { return Spline(topology, keys, K, material, options, &report); });
        std::vector<std::string> names;
        for (int i = 0; i < n; ++i) names.push_back("shapes[" + std::to_string(i) + "]");
        const nlohmann::json summary = internal::SplineSummaryJson(
            periodic, K, keys, names, report, {topology, options.fixed.mask, material, terms, "", accuracy, {}});
        return py::make_tuple(ToList(path), ToPython(summary));
      },
      py::arg("shapes"), py::arg("F"), py::arg("steps_per_segment") = 4, py::kw_only(), py::arg("times") = py::none(),
      py::arg("periodic") = false, SHELLSPACE_MATERIAL_ARGS, py::arg("fixed") = py::none(),
      py::arg("accuracy") = "default", py::arg("hessian") = NameOf(d.hessian), py::arg("ordering") = NameOf(d.ordering),
      py::arg("tolerance") = py::none(), py::arg("absolute_tolerance") = py::none(),
      py::arg("max_iterations") = py::none(), py::arg("threads") = d.num_threads,
      py::arg("reduce_model") = d.reduce_model, py::arg("progress") = py::none(),
      ("spline(shapes, F, steps_per_segment=4, *, ...) -> (path, report)\n\n"
       "The discrete spline through key frames (shellspace/spline.h, docs/splines.md): the path of\n"
       "K steps of least time-discrete squared acceleration F = 4 K^3 sum_k W[s_k, s~_k], started\n"
       "from the piecewise geodesic through them, the key frames kept bit for bit. Releases the\n"
       "GIL; Ctrl-C stops it between iterations.\n\n"
       "Args:\n"
       "    shapes: the key frames in time order, arrays (m x 3 floats) of one connectivity F\n"
       "        (open: at least 3; periodic: at least 2).\n"
       "    steps_per_segment: M, steps between consecutive key frames (K = (n - 1) M open, n M\n"
       "        periodic).\n"
       "    times: the key frames' step indices instead, increasing (open: one each, 0 .. K;\n"
       "        periodic: one more, the period K); default None.\n"
       "    periodic: a closed loop, the last segment returning to the first key frame.\n" +
       MaterialDoc() +
       "    fixed: vertex indices or a boolean mask, moving linearly between the key frames.\n"
       "    accuracy: preset of the tolerances and iteration caps, " + NamesDoc<Accuracy>() +
       " (default 'default'); explicit tolerances win.\n"
       "    hessian: " + NamesDoc<HessianSource>() + " (default '" + NameOf(d.hessian) + "').\n"
       "    ordering: " + NamesDoc<FillOrdering>() + " (default '" + NameOf(d.ordering) + "').\n"
       "    tolerance: of the reduced gradient, relative (default " + NumberDoc(d.relative_tolerance) + ").\n"
       "    absolute_tolerance: (default " + NumberDoc(d.absolute_tolerance) + ").\n"
       "    max_iterations: Gauss-Newton iterations (default " + std::to_string(d.max_iterations) + ").\n"
       "    threads: solver threads (default: the hardware threads, " + std::to_string(d.num_threads) + ").\n"
       "    reduce_model: leave out what fixed vertices make constant (default " +
       (d.reduce_model ? "True" : "False") + ").\n"
       "    progress: a callable receiving one line per iteration (default None).\n"
       "\nReturns the path (K + 1 shapes open, K periodic) and the summary dict of `shellspace\n"
       "spline` (spline_energy, dissipation, acceleration, key_frames, converged, ...).")
          .c_str());
}

}  // namespace python
}  // namespace shellspace
