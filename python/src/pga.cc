// The collection operations of worker threads, distances and pga, and saved principal
// geodesic analysis models: project.
#include <algorithm>

#include "convert.h"
#include "io/summary_json.h"
#include "shellspace/accuracy.h"
#include "shellspace/distances.h"
#include "shellspace/pga.h"
#include "shellspace/pga_model_io.h"

namespace shellspace {
namespace python {

namespace {

std::vector<std::string> ShapeNames(std::size_t n) {
  std::vector<std::string> names;
  for (std::size_t i = 0; i < n; ++i) names.push_back("shapes[" + std::to_string(i) + "]");
  return names;
}

// The collection and its topology (the connectivity F, the first shape's vertex count).
std::pair<Topology, std::vector<Positions>> ToCollection(const py::object& shapes, const py::object& F,
                                                         const std::string& what) {
  if (!py::isinstance<py::iterable>(shapes) || py::len(shapes) < 2) throw Error(what + ": give at least 2 shapes");
  const Positions first = ToPositions(*py::iter(shapes), "shapes[0]");
  Topology topology = ToTopology(F, static_cast<int>(first.rows()));
  std::vector<Positions> inputs = ToShapes(shapes, "shapes", topology);
  return {std::move(topology), std::move(inputs)};
}

// The tolerances as the tool's AddToleranceFlags set them after the preset, and the
// levels as its --levels.
void SetTolerances(const std::string& accuracy, std::optional<double> tolerance,
                   std::optional<double> absolute_tolerance, std::optional<int> max_iterations,
                   const py::object& levels, InterpolationOptions* interpolation) {
  ApplyAccuracy(ToEnum<Accuracy>(accuracy, "accuracy"), interpolation);
  if (tolerance) interpolation->relative_tolerance = *tolerance;
  if (absolute_tolerance) interpolation->absolute_tolerance = *absolute_tolerance;
  if (max_iterations) interpolation->max_iterations = *max_iterations;
  interpolation->levels = ToLevels(levels);
}

const char* kTolerancesDoc =
    "    accuracy: preset of the tolerances (see interpolate; default 'default').\n"
    "    tolerance, absolute_tolerance, max_iterations: each geodesic's, as for interpolate\n"
    "        (default: the preset's).\n";

}  // namespace

void RegisterPga(py::module_& m) {
  const InterpolationOptions d;
  const DistanceMatrixOptions dd;
  m.def(
      "distances",
      [](const py::object& shapes, const py::object& F, int steps, bool both_directions, double mu, double lambda,
         std::optional<double> bending_weight, std::optional<double> thickness, const std::string& terms,
         const py::object& fixed, const std::string& accuracy, std::optional<double> tolerance,
         std::optional<double> absolute_tolerance, std::optional<int> max_iterations, const py::object& levels,
         int threads, int workers, const py::object& progress) {
        const auto [topology, inputs] = ToCollection(shapes, F, "distances");
        const Material material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
        // As `shellspace distances` sets them up (apps/commands/distances.cc).
        DistanceMatrixOptions options;
        SetTolerances(accuracy, tolerance, absolute_tolerance, max_iterations, levels, &options.interpolation);
        options.num_steps = steps;
        options.both_directions = both_directions;
        options.interpolation.fixed.mask = ToFixedMask(fixed, topology.num_vertices);
        options.interpolation.num_threads = threads;
        options.num_workers = workers;
        Watcher watcher(progress);
        options.cancelled = watcher.Cancelled();
        const auto post = watcher.Post();
        if (post) {
          options.progress = [post](const DistanceProgress& p) {
            char line[200];
            std::snprintf(line, sizeof(line), "distances: pair %d of %d: %d -> %d, E %.9g, %d iterations%s", p.done,
                          p.total, p.pair->from, p.pair->to, p.pair->energy, p.pair->iterations,
                          p.pair->converged ? "" : ", NOT CONVERGED");
            post(line);
          };
        }
        DistanceMatrix result;
        watcher.Run([&] { result = ComputeDistanceMatrix(topology, inputs, material, options); });
        const nlohmann::json summary = internal::DistancesSummaryJson(
            options, result, ShapeNames(inputs.size()),
            {topology, options.interpolation.fixed.mask, material, terms, "", accuracy, {}});
        py::array_t<double> D({result.distances.rows(), result.distances.cols()});
        py::array_t<double> E({result.energies.rows(), result.energies.cols()});
        for (Eigen::Index i = 0; i < result.distances.rows(); ++i)
          for (Eigen::Index j = 0; j < result.distances.cols(); ++j) {
            D.mutable_at(i, j) = result.distances(i, j);
            E.mutable_at(i, j) = result.energies(i, j);
          }
        return py::make_tuple(D, E, ToPython(summary));
      },
      py::arg("shapes"), py::arg("F"), py::arg("steps") = dd.num_steps, py::kw_only(),
      py::arg("both_directions") = false, SHELLSPACE_MATERIAL_ARGS, py::arg("fixed") = py::none(),
      py::arg("accuracy") = "default", py::arg("tolerance") = py::none(), py::arg("absolute_tolerance") = py::none(),
      py::arg("max_iterations") = py::none(), py::arg("levels") = LevelsValue(d.levels), py::arg("threads") = 1,
      py::arg("workers") = 0,
      py::arg("progress") = py::none(),
      ("distances(shapes, F, steps=" + std::to_string(dd.num_steps) +
       ", *, ...) -> (D, E, report)\n\n"
       "The distance matrix of a collection (shellspace/distances.h): for every pair i < j (and j -> i\n"
       "with both_directions) the K-step discrete geodesic, its path energy E_ij = K sum_k W_k and\n"
       "distance D_ij = sqrt(E_ij). The pairs run concurrently on worker threads without the GIL;\n"
       "Ctrl-C stops them (no further pair starts, running ones stop at their next iteration) and\n"
       "raises KeyboardInterrupt.\n\n"
       "Args:\n"
       "    shapes: a sequence of n >= 2 arrays (m x 3 floats) of one connectivity F.\n"
       "    steps: K >= 1 of each geodesic.\n"
       "    both_directions: solve j -> i too (W is not symmetric); report the asymmetry.\n" +
       MaterialDoc() +
       "    fixed: vertex indices or a boolean mask, held at their linear blend in every path.\n" +
       kTolerancesDoc + LevelsDoc(d.levels) +
       "    threads: solver threads of each pair (default 1).\n"
       "    workers: pairs solved at once (default 0: hardware threads / threads); the results do\n"
       "        not depend on it.\n"
       "    progress: a callable receiving one line per finished pair (default None).\n"
       "\nReturns D and E (n x n float64, row i -> column j) and the summary dict of\n"
       "`shellspace distances` (energies, distances, lengths, pairs, converged, ...).")
          .c_str());

  m.def(
      "pga",
      [](const py::object& shapes, const py::object& F, int steps, const py::object& base, int modes,
         const py::object& weights, const py::object& sigmas, double mu, double lambda,
         std::optional<double> bending_weight, std::optional<double> thickness, const std::string& terms,
         const py::object& fixed, const std::string& accuracy, std::optional<double> tolerance,
         std::optional<double> absolute_tolerance, std::optional<int> max_iterations, const py::object& levels,
         int threads, const py::object& save_model, const py::object& progress) {
        const auto [topology, inputs] = ToCollection(shapes, F, "pga");
        const int n = static_cast<int>(inputs.size());
        if (steps < 1) throw Error("steps: expected >= 1, got " + std::to_string(steps));
        if (threads < 1) throw Error("threads: expected >= 1, got " + std::to_string(threads));
        const int max_modes = base.is_none() ? n - 1 : n;
        if (modes < 0 || modes > max_modes)
          throw Error("modes: expected 0 .. " + std::to_string(max_modes) + ", got " + std::to_string(modes));
        const std::vector<double> multiples =
            sigmas.is_none() ? DefaultSigmaMultiples() : py::cast<std::vector<double>>(sigmas);
        if (multiples.empty()) throw Error("sigmas: give at least one multiple of the standard deviation");
        const Material material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
        const Positions base_point = base.is_none() ? inputs[0] : ToShape(base, "base", topology);
        // As `shellspace pga` sets them up (apps/commands/pga.cc).
        PgaOptions options;
        options.num_steps = steps;
        if (!weights.is_none()) options.weights = py::cast<std::vector<double>>(weights);
        options.fixed.mask = ToFixedMask(fixed, topology.num_vertices);
        SetTolerances(accuracy, tolerance, absolute_tolerance, max_iterations, levels, &options.interpolation);
        ApplyAccuracy(ToEnum<Accuracy>(accuracy, "accuracy"), &options.extrapolation);
        options.extrapolation.max_iterations =
            std::max(options.extrapolation.max_iterations, PgaOptions().extrapolation.max_iterations);
        options.num_threads = threads;
        options.extrapolation.num_threads = threads;
        Watcher watcher(progress);
        options.cancelled = watcher.Cancelled();
        const auto post = watcher.Post();
        if (post) {
          options.progress = [post](int done, int total, const std::string& detail) {
            post("pga: logarithm " + std::to_string(done) + " of " + std::to_string(total) + ": " + detail);
          };
        }
        GeodesicPgaResult result;
        std::vector<std::vector<Positions>> geodesics;
        bool exp_converged = true;
        watcher.Run([&] {
          if (base.is_none()) {
            GeodesicPgaOptions pipeline;
            pipeline.pga = options;
            pipeline.mean.relative_tolerance = options.interpolation.relative_tolerance;
            pipeline.mean.absolute_tolerance = options.interpolation.absolute_tolerance;
            pipeline.mean.max_iterations = options.interpolation.max_iterations;
            pipeline.mean.num_threads = threads;
            pipeline.mean.progress = post;
            result = GeodesicPga(topology, inputs, material, pipeline);
          } else {
            result.model = PrincipalGeodesicAnalysis(topology, inputs, base_point, material, options, &result.report);
            result.converged = result.report.converged;
            result.message = result.report.message;
          }
        });
        const int count = modes == 0 ? result.model.num_modes() : modes;
        if (count > result.model.num_modes())
          throw Error("modes: " + std::to_string(count) + " exceeds the rank of the logarithms (" +
                      std::to_string(result.model.num_modes()) + " modes)");
        for (int j = 0; j < count; ++j) {
          bool ok = true;
          geodesics.push_back(Released([&] {
            return PrincipalGeodesic(topology, result.model, j, multiples, options.extrapolation, &ok);
          }));
          exp_converged = exp_converged && ok;
          if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        }
        const PgaModel& model = result.model;
        const bool converged = result.converged && exp_converged;
        const std::string message = !result.converged ? result.message
                                    : exp_converged   ? result.message
                                                      : "a principal geodesic's exponential did not converge";
        std::vector<std::string> files;
        if (!save_model.is_none()) {
          const std::string folder = py::cast<std::string>(py::str(save_model));
          SaveModel(folder, model);
          files.push_back(folder);
        }
        nlohmann::json principal = nlohmann::json::array();
        py::list geodesic_list;
        for (std::size_t j = 0; j < geodesics.size(); ++j) {
          principal.push_back(internal::PrincipalGeodesicJson(model, static_cast<int>(j), multiples, {}));
          geodesic_list.append(ToList(geodesics[j]));
        }
        const nlohmann::json summary = internal::PgaSummaryJson(
            steps, base.is_none() ? "geodesic mean" : "base", result, principal, ShapeNames(inputs.size()), converged,
            message, {topology, options.fixed.mask, material, terms, "", accuracy, files});
        py::dict out;
        out["mean"] = ToArray(model.mean);
        out["variances"] = ToArray(model.variances);
        out["explained_fractions"] = ToArray(model.ExplainedFractions());
        out["modes"] = ToList(model.modes);
        out["weights"] = py::cast(model.weights);
        out["principal_geodesics"] = geodesic_list;
        return py::make_tuple(out, ToPython(summary));
      },
      py::arg("shapes"), py::arg("F"), py::arg("steps") = PgaOptions().num_steps, py::kw_only(),
      py::arg("base") = py::none(), py::arg("modes") = 0, py::arg("weights") = py::none(),
      py::arg("sigmas") = py::none(), SHELLSPACE_MATERIAL_ARGS, py::arg("fixed") = py::none(),
      py::arg("accuracy") = "default", py::arg("tolerance") = py::none(), py::arg("absolute_tolerance") = py::none(),
      py::arg("max_iterations") = py::none(), py::arg("levels") = LevelsValue(d.levels),
      py::arg("threads") = d.num_threads, py::arg("save_model") = py::none(),
      py::arg("progress") = py::none(),
      ("pga(shapes, F, steps=" + std::to_string(PgaOptions().num_steps) +
       ", *, ...) -> (model, report)\n\n"
       "Principal geodesic analysis of a collection (shellspace/pga.h) at its geodesic mean m (or at\n"
       "base): the logarithms v_i = Log_m(s_i) (K-step geodesics from m, solved concurrently on\n"
       "worker threads without the GIL), their covariance in the metric g_m = 1/2 Hess_2 W[m, .],\n"
       "the variances lambda_j (units mu length^2) and g_m-orthonormal modes u_j, and the principal\n"
       "geodesics Exp_m(t sigma_j u_j) at the multiples t of sigma_j = sqrt(lambda_j). Ctrl-C stops\n"
       "it (no further solve starts, running ones stop at their next iteration) and raises\n"
       "KeyboardInterrupt.\n\n"
       "Args:\n"
       "    shapes: a sequence of n >= 2 arrays (m x 3 floats) of one connectivity F.\n"
       "    steps: K >= 1 of every logarithm and exponential.\n"
       "    base: the base point m (default None: the geodesic mean of the shapes).\n"
       "    modes: principal geodesics of the first J modes (default 0: every mode).\n"
       "    weights: a_i >= 0, one per shape, normalized (default None: equal).\n"
       "    sigmas: the multiples t (default -2, -1, 1, 2).\n" +
       MaterialDoc() +
       "    fixed: vertex indices or a boolean mask, moving linearly in every geodesic.\n" +
       kTolerancesDoc + LevelsDoc(d.levels) +
       "    threads: threads in total; the logarithms run concurrently (default: the hardware\n"
       "        threads, " + std::to_string(d.num_threads) + ").\n"
       "    save_model: a folder to write the model to, for project (default None: not saved).\n"
       "    progress: a callable receiving a line per logarithm and mean iteration (default None).\n"
       "\nReturns the model as a dict (mean: m x 3, variances and explained_fractions: every\n"
       "eigenvalue's, modes: the kept u_j, weights, principal_geodesics: per mode the shapes at\n"
       "the multiples) and the summary dict of `shellspace pga` (variances, rank, logarithms,\n"
       "mean, converged, ...).")
          .c_str());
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
