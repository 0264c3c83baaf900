// Saved principal geodesic analysis models: project.
#include <algorithm>

#include "convert.h"
#include "io/summary_json.h"
#include "shellspace/accuracy.h"
#include "shellspace/pga.h"
#include "shellspace/pga_model_io.h"

namespace shellspace {
namespace python {

void RegisterPga(py::module_& m) {
  const InterpolationOptions d;
  m.def(
      "project",
      [](const py::object& V, const py::object& F, const std::string& model_folder, int num_modes,
         const std::string& accuracy, std::optional<double> tolerance, std::optional<double> absolute_tolerance,
         std::optional<int> max_iterations, int threads, const py::object& progress) {
        const PgaModel model = LoadModel(model_folder);
        const Topology topology = Topology::FromFaces(model.faces, static_cast<int>(model.mean.rows()));
        const Positions shape = ToShape(V, "V", topology);
        if (!topology.SameConnectivity(ToFaces(F), topology.num_vertices))
          throw Error("F: not the connectivity of the model " + model_folder);
        const int modes = num_modes == 0 ? model.num_modes() : num_modes;
        if (modes < 1 || modes > model.num_modes())
          throw Error("num_modes: expected 1 .. the model's " + std::to_string(model.num_modes()) + " (0: all), got " +
                      std::to_string(num_modes));
        if (threads < 1) throw Error("threads: expected >= 1, got " + std::to_string(threads));
        // As `shellspace project` sets them up (apps/commands/project.cc).
        InterpolationOptions interpolation;
        ApplyAccuracy(ToEnum<Accuracy>(accuracy, "accuracy"), &interpolation);
        if (tolerance) interpolation.relative_tolerance = *tolerance;
        if (absolute_tolerance) interpolation.absolute_tolerance = *absolute_tolerance;
        if (max_iterations) interpolation.max_iterations = *max_iterations;
        interpolation.num_threads = threads;
        interpolation.progress = ProgressHook(progress);
        ExtrapolationOptions extrapolation = PgaOptions().extrapolation;
        ApplyAccuracy(ToEnum<Accuracy>(accuracy, "accuracy"), &extrapolation);
        // The preset caps a geodesic step's iterations; PGA's shots are longer (PgaOptions).
        extrapolation.max_iterations = std::max(extrapolation.max_iterations, PgaOptions().extrapolation.max_iterations);
        extrapolation.num_threads = threads;
        const Projection p =
            Released([&] { return Project(topology, model, shape, modes, interpolation, extrapolation); });
        const nlohmann::json summary = internal::ProjectionSummaryJson(model, modes, p, "V", model_folder, {});
        return py::make_tuple(ToArray(Eigen::VectorXd(p.coefficients.head(modes))), ToArray(p.reconstruction),
                              ToPython(summary));
      },
      py::arg("V"), py::arg("F"), py::arg("model"), py::arg("num_modes") = 0, py::kw_only(),
      py::arg("accuracy") = "default", py::arg("tolerance") = py::none(), py::arg("absolute_tolerance") = py::none(),
      py::arg("max_iterations") = py::none(), py::arg("threads") = d.num_threads, py::arg("progress") = py::none(),
      ("project(V, F, model, num_modes=0, *, ...) -> (coefficients, reconstruction, report)\n\n"
       "The coordinates of the shape V in a saved principal geodesic analysis model (the folder\n"
       "`shellspace pga --out DIR` writes as DIR/model; shellspace/pga.h): v = Log_m(V),\n"
       "c_j = g_m(v, u_j) for the first J = num_modes modes, and the reconstruction\n"
       "Exp_m(sum_j c_j u_j) with its error W[V, reconstruction]. Releases the GIL; Ctrl-C stops it\n"
       "between the logarithm's iterations.\n\n"
       "Args:\n"
       "    V: n x 3 floats with the model's connectivity F (m x 3 integers, checked).\n"
       "    model: the model folder; num_modes: J (0, the default: every mode of the model).\n"
       "    accuracy: preset of the tolerances, " + NamesDoc<Accuracy>() + ".\n"
       "    tolerance, absolute_tolerance, max_iterations: the logarithm's geodesic, as for\n"
       "        interpolate (default: the preset's; " + NumberDoc(d.relative_tolerance) + ", " +
       NumberDoc(d.absolute_tolerance) + ", " + std::to_string(d.max_iterations) + ").\n"
       "    threads: solver threads (default: the hardware threads, " + std::to_string(d.num_threads) + ").\n"
       "    progress: a callable receiving one line per iteration (default None).\n"
       "\nReturns the J coefficients (units length * sqrt(mu)), the reconstruction (n x 3) and the\n"
       "summary dict of `shellspace project` (coefficients_in_sigmas, error, aligned_rms_distance, ...).")
          .c_str());
}

}  // namespace python
}  // namespace shellspace
