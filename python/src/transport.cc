// Schild's ladder and geodesic triangles: transport, combine, holonomy, triangle
// (TransportOptions).
#include "convert.h"
#include "io/summary_json.h"
#include "shellspace/accuracy.h"
#include "shellspace/transport.h"

namespace shellspace {
namespace python {

namespace {

struct LadderArgs {
  int steps;
  std::optional<double> epsilon;
  std::string solver, accuracy;
  std::optional<double> absolute_tolerance;
  bool warm_start, reuse_factorization;
};

#define SHELLSPACE_LADDER_ARGS                                                                              \
  py::arg("steps") = TransportOptions().num_steps, py::arg("epsilon") = py::none(),                        \
      py::arg("fixed") = py::none(), py::arg("solver") = NameOf(TransportOptions().interpolation.solver),  \
      py::arg("accuracy") = "default", py::arg("absolute_tolerance") = py::none(),                        \
      py::arg("warm_start") = TransportOptions().warm_start,                                               \
      py::arg("reuse_factorization") = TransportOptions().extrapolation.reuse_factorization,               \
      py::arg("progress") = py::none()

std::string LadderDoc() {
  const TransportOptions d;
  return "    steps: K of each parallelogram's diagonals, even (default " + std::to_string(d.num_steps) + ").\n"
         "    epsilon: the variation's scale while transported, in (0, 1]; None (default): the largest\n"
         "        1-2-5 value from 1 down to " + NumberDoc(TransportOptions::kMinimumAutomaticEpsilon) +
         " whose estimated error of the transported variation\n"
         "        is at most " + NumberDoc(d.epsilon_tolerance) + " (report: epsilon, epsilon_error_estimate).\n"
         "    fixed: vertex indices or a boolean mask of n; moved linearly in every geodesic.\n"
         "    solver: the geodesics' solver, " + NamesDoc<InterpolationSolver>() + " (default '" +
         NameOf(d.interpolation.solver) + "').\n"
         "    accuracy: preset of both solvers' tolerances, " + NamesDoc<Accuracy>() + ".\n"
         "    absolute_tolerance: the geodesics' EL floor (default: the preset's; " +
         NumberDoc(d.interpolation.absolute_tolerance) + ").\n"
         "    warm_start: start each rung's geodesics from the previous rung's (default " +
         (d.warm_start ? "True" : "False") + ").\n"
         "    reuse_factorization: the extrapolation steps' (default " +
         (d.extrapolation.reuse_factorization ? "True" : "False") + ").\n"
         "    progress: a callable receiving one line per rung (default None).\n";
}

// As the CLI's ladder commands set them up (PrepareLadder in apps/commands/transport.cc).
TransportOptions ToTransportOptions(const LadderArgs& a, std::vector<bool> fixed, const py::object& progress) {
  TransportOptions options;
  options.num_steps = a.steps;
  options.epsilon = a.epsilon;
  options.warm_start = a.warm_start;
  options.fixed.mask = std::move(fixed);
  const InterpolationSolver solver = ToEnum<InterpolationSolver>(a.solver, "solver");
  options.interpolation.solver = solver;
  ApplyAccuracy(ToEnum<Accuracy>(a.accuracy, "accuracy"), &options);  // before the explicit settings
  if (a.absolute_tolerance) {
    options.interpolation.absolute_tolerance = *a.absolute_tolerance;
    options.interpolation.continue_to_rounding_floor = false;  // as the CLI's
  }
  options.extrapolation.reuse_factorization = a.reuse_factorization;
  options.progress = ProgressHook(progress);
  return options;
}

internal::SummaryRun Run(const Topology& topology, const TransportOptions& options, const Material& material,
                         const std::string& terms, const LadderArgs& a) {
  return {topology, options.fixed.mask, material, terms, a.solver, a.accuracy, {}};
}

}  // namespace

void RegisterTransport(py::module_& m) {
  m.def(
      "transport",
      [](const py::object& base, const py::object& target, const py::object& variation, const py::object& F,
         int rungs, double mu, double lambda, std::optional<double> bending_weight, std::optional<double> thickness,
         const std::string& terms, int steps, std::optional<double> epsilon, const py::object& fixed, const std::string& solver,
         const std::string& accuracy, std::optional<double> absolute_tolerance, bool warm_start,
         bool reuse_factorization, const py::object& progress) {
        const Positions a = ToPositions(base, "base");
        const Topology topology = ToTopology(F, static_cast<int>(a.rows()));
        const Positions b = ToShape(target, "target", topology);
        const Positions c = ToShape(variation, "variation", topology);
        const Material material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
        const LadderArgs args{steps, epsilon, solver, accuracy, absolute_tolerance, warm_start, reuse_factorization};
        const TransportOptions options =
            ToTransportOptions(args, ToFixedMask(fixed, topology.num_vertices), progress);
        if (rungs < 1) throw Error("rungs: expected >= 1, got " + std::to_string(rungs));
        InterpolationReport base_report;
        Path path;
        const TransportResult r = Released([&] {
          path = Geodesic(topology, a, b, rungs, material, options, &base_report);
          return Transport(topology, path, c, material, options);
        });
        const nlohmann::json summary = internal::TransportSummaryJson(options, rungs, base_report, path.back(), r, a,
                                                                      c, Run(topology, options, material, terms, args));
        return py::make_tuple(ToArray(r.shape), ToList(path), ToPython(summary));
      },
      py::arg("base"), py::arg("target"), py::arg("variation"), py::arg("F"), py::arg("rungs"), py::kw_only(),
      SHELLSPACE_MATERIAL_ARGS, SHELLSPACE_LADDER_ARGS,
      ("transport(base, target, variation, F, rungs, *, ...) -> (transported, path, report)\n\n"
       "Parallel transport by Schild's ladder (shellspace/transport.h): the variation base ->\n"
       "variation carried along the N-step (N = rungs) discrete geodesic base -> target, one\n"
       "geodesic parallelogram per step. Releases the GIL; Ctrl-C stops it between rungs.\n\n"
       "Args:\n"
       "    base, target, variation: n x 3 float arrays of one connectivity F (m x 3 integers).\n"
       "    rungs: N >= 1.\n" +
       MaterialDoc() + LadderDoc() +
       "\nReturns the shape at target carrying the variation, the base geodesic (N + 1 arrays) and\n"
       "the summary dict of `shellspace transport` (transported_energy, variation_energy, rungs, ...).")
          .c_str());
  m.def(
      "combine",
      [](const py::object& S, const py::object& S1, const py::object& S2, const py::object& F,
         const std::string& method, int rungs, double mu, double lambda, std::optional<double> bending_weight,
         std::optional<double> thickness, const std::string& terms, int steps, std::optional<double> epsilon, const py::object& fixed,
         const std::string& solver, const std::string& accuracy, std::optional<double> absolute_tolerance,
         bool warm_start, bool reuse_factorization, const py::object& progress) {
        const Positions s = ToPositions(S, "S");
        const Topology topology = ToTopology(F, static_cast<int>(s.rows()));
        const Positions first = ToShape(S1, "S1", topology);
        const Positions second = ToShape(S2, "S2", topology);
        const Material material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
        const CombineMethod which = ToEnum<CombineMethod>(method, "method");
        const LadderArgs args{steps, epsilon, solver, accuracy, absolute_tolerance, warm_start, reuse_factorization};
        const TransportOptions options =
            ToTransportOptions(args, ToFixedMask(fixed, topology.num_vertices), progress);
        const CombineResult r =
            Released([&] { return Combine(topology, s, first, second, which, rungs, material, options); });
        const nlohmann::json summary =
            internal::CombineMethodJson(options, r, s, Run(topology, options, material, terms, args));
        return py::make_tuple(ToArray(r.transport.shape), ToList(r.base), ToPython(summary));
      },
      py::arg("S"), py::arg("S1"), py::arg("S2"), py::arg("F"), py::arg("method"), py::arg("rungs"), py::kw_only(),
      SHELLSPACE_MATERIAL_ARGS, SHELLSPACE_LADDER_ARGS,
      ("combine(S, S1, S2, F, method, rungs, *, ...) -> (combined, path, report)\n\n"
       "Combines the variations s' = S1 and s'' = S2 of s = S into s''' (paper Fig. 6): method 'A'\n"
       "one parallelogram (s, s', s''); 'B' transports (s, s'') along the rungs-step geodesic\n"
       "s -> s'; 'C' transports (s, s') along s -> s''.\n\n"
       "Args:\n"
       "    S, S1, S2: n x 3 float arrays of one connectivity F (m x 3 integers).\n"
       "    method: " + NamesDoc<CombineMethod>() + "; rungs: steps of the geodesic transported along (B, C).\n" +
       MaterialDoc() + LadderDoc() +
       "\nReturns s''', the path transported along and that method's entry of the `shellspace combine`\n"
       "summary's 'methods' (the ladder's keys and energy_from_s = W[s, s''']).")
          .c_str());
  m.def(
      "holonomy",
      [](const py::object& V0, const py::object& V1, const py::object& V2, const py::object& variation,
         const py::object& F, int edge_steps, double mu, double lambda, std::optional<double> bending_weight,
         std::optional<double> thickness, const std::string& terms, int steps, std::optional<double> epsilon, const py::object& fixed,
         const std::string& solver, const std::string& accuracy, std::optional<double> absolute_tolerance,
         bool warm_start, bool reuse_factorization, const py::object& progress) {
        const Positions v0 = ToPositions(V0, "V0");
        const Topology topology = ToTopology(F, static_cast<int>(v0.rows()));
        const std::array<Positions, 3> vertices{v0, ToShape(V1, "V1", topology), ToShape(V2, "V2", topology)};
        const Positions c = ToShape(variation, "variation", topology);
        const Material material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
        const LadderArgs args{steps, epsilon, solver, accuracy, absolute_tolerance, warm_start, reuse_factorization};
        const TransportOptions options =
            ToTransportOptions(args, ToFixedMask(fixed, topology.num_vertices), progress);
        const HolonomyResult h =
            Released([&] { return Holonomy(topology, vertices, c, edge_steps, material, options); });
        const nlohmann::json summary = internal::HolonomySummaryJson(options, edge_steps, v0, h,
                                                                     Run(topology, options, material, terms, args));
        return py::make_tuple(ToArray(h.returned), ToList(h.loop), ToPython(summary));
      },
      py::arg("V0"), py::arg("V1"), py::arg("V2"), py::arg("variation"), py::arg("F"), py::arg("edge_steps"),
      py::kw_only(), SHELLSPACE_MATERIAL_ARGS, SHELLSPACE_LADDER_ARGS,
      ("holonomy(V0, V1, V2, variation, F, edge_steps, *, ...) -> (returned, loop, report)\n\n"
       "Transports the variation V0 -> variation around the geodesic triangle V0 -> V1 -> V2 -> V0\n"
       "(edge_steps rungs per edge) and measures the L2(V0) distance (lumped areas, after rigid\n"
       "alignment when nothing is fixed) between the returned and the initial variation (paper\n"
       "Fig. 11).\n\n"
       "Args:\n"
       "    V0, V1, V2, variation: n x 3 float arrays of one connectivity F (m x 3 integers).\n" +
       MaterialDoc() + LadderDoc() +
       "\nReturns the returned variation shape (aligned), the closed loop (3 edge_steps + 1 arrays)\n"
       "and the summary dict of `shellspace holonomy` (holonomy_l2, variation_l2, relative_holonomy, ...).")
          .c_str());
  m.def(
      "triangle",
      [](const py::object& V0, const py::object& V1, const py::object& V2, const py::object& F, int edge_steps,
         int spoke_steps, double mu, double lambda, std::optional<double> bending_weight,
         std::optional<double> thickness, const std::string& terms, const py::object& fixed, const std::string& solver,
         const std::string& accuracy, std::optional<double> absolute_tolerance, const py::object& progress) {
        const Positions v0 = ToPositions(V0, "V0");
        const Topology topology = ToTopology(F, static_cast<int>(v0.rows()));
        const std::array<Positions, 3> vertices{v0, ToShape(V1, "V1", topology), ToShape(V2, "V2", topology)};
        const Material material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
        if (edge_steps < 1) throw Error("edge_steps: expected >= 1, got " + std::to_string(edge_steps));
        if (spoke_steps < 1) throw Error("spoke_steps: expected >= 1, got " + std::to_string(spoke_steps));
        const TransportOptions defaults;
        const LadderArgs args{spoke_steps, defaults.epsilon, solver, accuracy, absolute_tolerance,
                              defaults.warm_start, defaults.extrapolation.reuse_factorization};
        const TransportOptions options =
            ToTransportOptions(args, ToFixedMask(fixed, topology.num_vertices), progress);
        const TriangleResult t = Released(
            [&] { return GeodesicTriangle(topology, vertices, edge_steps, spoke_steps, material, options); });
        const nlohmann::json summary =
            internal::TriangleSummaryJson(edge_steps, spoke_steps, t, Run(topology, options, material, terms, args));
        py::list edges, spokes;
        for (int e = 0; e < 3; ++e) {
          edges.append(ToList(t.edges[e]));
          spokes.append(ToList(t.spokes[e]));
        }
        return py::make_tuple(ToArray(t.barycenter), edges, spokes, ToPython(summary));
      },
      py::arg("V0"), py::arg("V1"), py::arg("V2"), py::arg("F"), py::arg("edge_steps"), py::arg("spoke_steps"),
      py::kw_only(), SHELLSPACE_MATERIAL_ARGS, py::arg("fixed") = py::none(),
      py::arg("solver") = NameOf(TransportOptions().interpolation.solver), py::arg("accuracy") = "default",
      py::arg("absolute_tolerance") = py::none(), py::arg("progress") = py::none(),
      ("triangle(V0, V1, V2, F, edge_steps, spoke_steps, *, ...) -> (barycenter, edges, spokes, report)\n\n"
       "The geodesic triangle V0 V1 V2 and its barycenter M = argmin sum_i E[M -> V_i] (paper\n"
       "Fig. 10): the edge geodesics (edge_steps steps), the spokes M -> V_i (spoke_steps), and for\n"
       "every inner edge point P_t the distance d(M, P_t) against Stewart's flat comparison value.\n\n"
       "Args:\n"
       "    V0, V1, V2: n x 3 float arrays of one connectivity F (m x 3 integers).\n" +
       MaterialDoc() +
       "    fixed, solver, accuracy, absolute_tolerance, progress: as for transport.\n"
       "\nReturns M, the three edge paths, the three spokes and the summary dict of\n"
       "`shellspace triangle` (edge_lengths, vertex_distances, objective, points, ...).")
          .c_str());
}

}  // namespace python
}  // namespace shellspace
