// The metric's eigenmodes and the means of collections: modes, mean.
#include "convert.h"
#include "io/summary_json.h"
#include "shellspace/accuracy.h"
#include "shellspace/eigenmodes.h"
#include "shellspace/mean.h"

namespace shellspace {
namespace python {

void RegisterCollections(py::module_& m) {
  const EigenmodeOptions modes_defaults;
  m.def(
      "modes",
      [](const py::object& V, const py::object& F, int num_modes, double mu, double lambda,
         std::optional<double> bending_weight, std::optional<double> thickness, const std::string& terms,
         bool generalized, const std::string& hessian, const std::string& accuracy, std::optional<double> tolerance,
         std::optional<int> max_iterations) {
        const Positions shape = ToPositions(V, "V");
        const Topology topology = ToTopology(F, static_cast<int>(shape.rows()));
        const Material material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
        if (num_modes < 1) throw Error("num_modes: expected >= 1, got " + std::to_string(num_modes));
        EigenmodeOptions options;
        ApplyAccuracy(ToEnum<Accuracy>(accuracy, "accuracy"), &options);
        options.num_modes = num_modes;
        options.generalized = generalized;
        options.hessian = ToEnum<HessianSource>(hessian, "hessian");
        if (tolerance) options.tolerance = *tolerance;
        if (max_iterations) options.max_iterations = *max_iterations;
        const Eigenmodes e = Released([&] { return MetricEigenmodes(topology, shape, material, options); });
        const std::vector<bool> no_fixed;
        const nlohmann::json summary = internal::ModesSummaryJson(
            e, options, {}, hessian, {topology, no_fixed, material, terms, "", accuracy, {}});
        return py::make_tuple(ToArray(e.values), ToList(e.modes), ToPython(summary));
      },
      py::arg("V"), py::arg("F"), py::arg("num_modes") = modes_defaults.num_modes, py::kw_only(),
      SHELLSPACE_MATERIAL_ARGS, py::arg("generalized") = modes_defaults.generalized,
      py::arg("hessian") = NameOf(modes_defaults.hessian), py::arg("accuracy") = "default",
      py::arg("tolerance") = py::none(), py::arg("max_iterations") = py::none(),
      ("modes(V, F, num_modes=" + std::to_string(modes_defaults.num_modes) +
       ", *, ...) -> (eigenvalues, modes, report)\n\n"
       "The smallest non-trivial eigenpairs of the metric G = 1/2 d_2^2 W[s, s] at s = V\n"
       "(shellspace/eigenmodes.h): G v = lambda M v with the lumped vertex areas M (generalized), or\n"
       "G v = lambda v; the rigid motions (eigenvalues ~0) excluded. Eigenvalues in mu (energy per\n"
       "area per length^2 of displacement, generalized); modes n x 3, M-orthonormal, ascending.\n\n"
       "Args:\n"
       "    V: n x 3 floats; F: m x 3 integers; num_modes >= 1.\n" +
       MaterialDoc() +
       "    generalized: with the mass matrix (default " + (modes_defaults.generalized ? "True" : "False") + ").\n"
       "    hessian: " + NamesDoc<HessianSource>() + " (default '" + NameOf(modes_defaults.hessian) + "').\n"
       "    accuracy: preset of the Ritz tolerance, " + NamesDoc<Accuracy>() + ".\n"
       "    tolerance: Spectra's relative tolerance (default: the preset's; " +
       NumberDoc(modes_defaults.tolerance) + ").\n"
       "    max_iterations: Spectra restarts (default: the preset's; " + std::to_string(modes_defaults.max_iterations) +
       ").\n"
       "\nReturns the eigenvalues (float64 array), the modes (list of n x 3 arrays) and the summary\n"
       "dict of `shellspace modes` without a shot (modes, rigid_eigenvalues, shift, ...).")
          .c_str());

  const MeanOptions d;
  m.def(
      "mean",
      [](const py::object& shapes, const py::object& F, std::optional<int> steps, const py::object& weights,
         double mu, double lambda, std::optional<double> bending_weight, std::optional<double> thickness,
         const std::string& terms, const py::object& fixed, const py::object& initial_mean,
         const std::string& accuracy, const std::string& hessian, const std::string& linear_solver,
         const std::string& ordering, bool coarse_to_fine, std::optional<double> tolerance,
         std::optional<double> absolute_tolerance, std::optional<int> max_iterations, int threads,
         bool reduce_model, const py::object& progress) {
        if (!py::isinstance<py::iterable>(shapes) || py::len(shapes) == 0)
          throw Error("mean: give at least one shape");
        const Positions first = ToPositions(*py::iter(shapes), "shapes[0]");
        const Topology topology = ToTopology(F, static_cast<int>(first.rows()));
        const std::vector<Positions> inputs = ToShapes(shapes, "shapes", topology);
        const Material material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
        if (steps && *steps < 1) throw Error("steps: expected >= 1, got " + std::to_string(*steps));
        MeanOptions options;
        ApplyAccuracy(ToEnum<Accuracy>(accuracy, "accuracy"), &options);  // before the explicit settings
        if (!weights.is_none()) options.weights = py::cast<std::vector<double>>(weights);
        options.fixed.mask = ToFixedMask(fixed, topology.num_vertices);
        if (!initial_mean.is_none()) options.initial_mean = ToShape(initial_mean, "initial_mean", topology);
        options.hessian = ToEnum<HessianSource>(hessian, "hessian");
        options.linear_solver = ToEnum<NewtonLinearSolver>(linear_solver, "linear_solver");
        options.ordering = ToEnum<FillOrdering>(ordering, "ordering");
        options.coarse_to_fine = coarse_to_fine;
        if (tolerance) options.relative_tolerance = *tolerance;
        if (absolute_tolerance) options.absolute_tolerance = *absolute_tolerance;
        if (tolerance || absolute_tolerance) options.continue_to_rounding_floor = false;  // as the CLI's
        if (max_iterations) options.max_iterations = *max_iterations;
        if (threads < 1) throw Error("threads: expected >= 1, got " + std::to_string(threads));
        options.num_threads = threads;
        options.reduce_model = reduce_model;
        options.progress = ProgressHook(progress);
        MeanReport report;
        const GeodesicMeanResult result = Released([&] {
          if (steps) return GeodesicMean(topology, inputs, *steps, material, options, &report);
          GeodesicMeanResult average;
          average.mean = ElasticAverage(topology, inputs, material, options, &report);
          return average;
        });
        std::vector<std::string> names;
        for (std::size_t i = 0; i < inputs.size(); ++i) names.push_back("shapes[" + std::to_string(i) + "]");
        const nlohmann::json summary =
            internal::MeanSummaryJson(steps.has_value(), steps.value_or(1), report, names, !initial_mean.is_none(),
                                      {topology, options.fixed.mask, material, terms, "", accuracy, {}});
        py::list paths;
        for (const Path& path : result.paths) paths.append(ToList(path));
        return py::make_tuple(ToArray(result.mean), paths, ToPython(summary));
      },
      py::arg("shapes"), py::arg("F"), py::arg("steps") = py::none(), py::kw_only(), py::arg("weights") = py::none(),
      SHELLSPACE_MATERIAL_ARGS, py::arg("fixed") = py::none(), py::arg("initial_mean") = py::none(),
      py::arg("accuracy") = "default", py::arg("hessian") = NameOf(d.hessian),
      py::arg("linear_solver") = NameOf(d.linear_solver), py::arg("ordering") = NameOf(d.ordering),
      py::arg("coarse_to_fine") = d.coarse_to_fine, py::arg("tolerance") = py::none(),
      py::arg("absolute_tolerance") = py::none(), py::arg("max_iterations") = py::none(),
      py::arg("threads") = d.num_threads, py::arg("reduce_model") = d.reduce_model, py::arg("progress") = py::none(),
      ("mean(shapes, F, steps=None, *, ...) -> (mean, paths, report)\n\n"
       "Without steps the elastic average argmin_s sum_i a_i W[s_i, s] (the inputs deformed into the\n"
       "mean); with steps = K the geodesic (Frechet) mean argmin sum_i a_i E_K[s_i, ..., s], jointly\n"
       "over the mean and the K - 1 inner shapes of each path (shellspace/mean.h). Releases the GIL;\n"
       "Ctrl-C stops it between Newton iterations.\n\n"
       "Args:\n"
       "    shapes: a sequence of n x 3 float arrays of one connectivity F (m x 3 integers).\n"
       "    steps: K >= 1 of each path for the geodesic mean (default None: the elastic average).\n"
       "    weights: a_i >= 0, one per shape, normalized (default None: equal).\n" +
       MaterialDoc() +
       "    fixed: vertex indices or a boolean mask of n; held at their weighted average.\n"
       "    initial_mean: the starting mean (default None: see shellspace/mean.h).\n"
       "    accuracy: preset of the tolerances, " + NamesDoc<Accuracy>() + ".\n"
       "    hessian: " + NamesDoc<HessianSource>() + " (default '" + NameOf(d.hessian) + "').\n"
       "    linear_solver: the elastic average's, " + NamesDoc<NewtonLinearSolver>() + " (default '" +
       NameOf(d.linear_solver) + "').\n"
       "    ordering: " + NamesDoc<FillOrdering>() + " (default '" + NameOf(d.ordering) + "').\n"
       "    coarse_to_fine: geodesic mean with K/2 steps first (default " + (d.coarse_to_fine ? "True" : "False") +
       ").\n"
       "    tolerance: relative to the gradient at the start (default: the preset's; " +
       NumberDoc(d.relative_tolerance) + ").\n"
       "    absolute_tolerance: (default: the preset's; " + NumberDoc(d.absolute_tolerance) + ").\n"
       "    max_iterations: Newton iterations (default: the preset's; " + std::to_string(d.max_iterations) + ").\n"
       "    threads: Newton's threads (default: the hardware threads, " + std::to_string(d.num_threads) + ").\n"
       "    reduce_model: (default " + (d.reduce_model ? "True" : "False") + ").\n"
       "    progress: a callable receiving one line per Newton iteration (default None).\n"
       "\nReturns the mean (n x 3), the paths s_i .. mean (geodesic mean; [] for the elastic average)\n"
       "and the summary dict of `shellspace mean` (objective, inputs with weight and energy, ...).")
          .c_str());
}

}  // namespace python
}  // namespace shellspace
