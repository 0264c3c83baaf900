// Geodesics: interpolate, log (InterpolationOptions) and extrapolate, exp
// (ExtrapolationOptions).
#include "convert.h"
#include "io/summary_json.h"
#include "shellspace/accuracy.h"
#include "shellspace/extrapolation.h"
#include "shellspace/interpolation.h"

namespace shellspace {
namespace python {

namespace {

// The keyword arguments of InterpolationOptions, as the CLI's interpolate flags.
struct InterpolationArgs {
  std::string accuracy, solver, hessian, linear_solver, ordering, init;
  bool coarse_to_fine;
  int continuation;
  py::object levels;
  std::optional<double> tolerance, absolute_tolerance;
  std::optional<int> max_iterations;
  double time_limit;
  int threads;
  bool reduce_model;
};

#define SHELLSPACE_INTERPOLATION_ARGS                                                                              \
  py::arg("fixed") = py::none(), py::arg("accuracy") = "default",                                                  \
      py::arg("solver") = NameOf(InterpolationOptions().solver), py::arg("hessian") = NameOf(InterpolationOptions().hessian), \
      py::arg("linear_solver") = NameOf(InterpolationOptions().linear_solver),                                     \
      py::arg("ordering") = NameOf(InterpolationOptions().ordering),                                               \
      py::arg("init") = NameOf(InterpolationOptions().initial_path),                                               \
      py::arg("coarse_to_fine") = InterpolationOptions().coarse_to_fine,                                           \
      py::arg("continuation") = InterpolationOptions().continuation_levels,                                        \
      py::arg("levels") = LevelsValue(InterpolationOptions().levels), py::arg("tolerance") = py::none(),           \
      py::arg("absolute_tolerance") = py::none(), py::arg("max_iterations") = py::none(),                          \
      py::arg("time_limit") = InterpolationOptions().time_limit_seconds,                                           \
      py::arg("threads") = InterpolationOptions().num_threads, py::arg("reduce_model") = InterpolationOptions().reduce_model, \
      py::arg("progress") = py::none()

std::string InterpolationDoc() {
  const InterpolationOptions d;
  return "    fixed: vertex indices or a boolean mask of n; held at their linear blend of the ends.\n"
         "    accuracy: preset of the tolerances, " + NamesDoc<Accuracy>() + " (shellspace/accuracy.h).\n"
         "    solver: " + NamesDoc<InterpolationSolver>() + " (default '" + NameOf(d.solver) + "').\n"
         "    hessian: Newton's Hessian, " + NamesDoc<HessianSource>() + " (default '" + NameOf(d.hessian) + "').\n"
         "    linear_solver: " + NamesDoc<NewtonLinearSolver>() + " (default '" + NameOf(d.linear_solver) + "').\n"
         "    ordering: fill-reducing ordering, " + NamesDoc<FillOrdering>() + " (default '" + NameOf(d.ordering) + "').\n"
         "    init: initial path, " + NamesDoc<InitialPath>() + " (default '" + NameOf(d.initial_path) + "').\n"
         "    coarse_to_fine: solve with K/2 steps first (default " + (d.coarse_to_fine ? "True" : "False") + ").\n"
         "    continuation: levels of continuation in eta (-1: automatic; default " +
         std::to_string(d.continuation_levels) + ").\n" +
         LevelsDoc(d.levels) +
         "    tolerance: stop at an Euler-Lagrange residual of this times the linear blend's\n"
         "        (default: the accuracy preset's; 'default' is " + NumberDoc(d.relative_tolerance) + ").\n"
         "    absolute_tolerance: EL residual floor, units mu * length (default: the preset's; " +
         NumberDoc(d.absolute_tolerance) + ").\n"
         "    max_iterations: Newton iterations per solve (default: the preset's; " +
         std::to_string(d.max_iterations) + ").\n"
         "    time_limit: seconds for the whole call, 0 for none (default " + NumberDoc(d.time_limit_seconds) +
         "); where they run out\n"
         "        it returns its current path unconverged, termination 'time_limit'.\n"
         "    threads: solver threads (default: the hardware threads, " + std::to_string(d.num_threads) + ").\n"
         "    reduce_model: model only what the fixed vertices leave variable (default " +
         (d.reduce_model ? "True" : "False") + ").\n"
         "    progress: a callable receiving one line per iteration (default None).\n";
}

InterpolationOptions ToInterpolationOptions(const InterpolationArgs& a, std::vector<bool> fixed) {
  InterpolationOptions options;
  ApplyAccuracy(ToEnum<Accuracy>(a.accuracy, "accuracy"), &options);  // before the explicit settings
  options.solver = ToEnum<InterpolationSolver>(a.solver, "solver");
  options.hessian = ToEnum<HessianSource>(a.hessian, "hessian");
  options.linear_solver = ToEnum<NewtonLinearSolver>(a.linear_solver, "linear_solver");
  options.ordering = ToEnum<FillOrdering>(a.ordering, "ordering");
  options.initial_path = ToEnum<InitialPath>(a.init, "init");
  options.coarse_to_fine = a.coarse_to_fine;
  if (a.continuation < -1 || a.continuation > 12)
    throw Error("continuation: expected -1 .. 12, got " + std::to_string(a.continuation));
  options.continuation_levels = a.continuation;
  options.levels = ToLevels(a.levels);
  if (a.tolerance) options.relative_tolerance = *a.tolerance;
  if (a.absolute_tolerance) options.absolute_tolerance = *a.absolute_tolerance;
  // An explicit tolerance wins over the reference preset's continuation (as the CLI's).
  if (a.tolerance || a.absolute_tolerance) options.continue_to_rounding_floor = false;
  if (a.max_iterations) options.max_iterations = *a.max_iterations;
  options.time_limit_seconds = a.time_limit;
  if (a.threads < 1) throw Error("threads: expected >= 1, got " + std::to_string(a.threads));
  options.num_threads = a.threads;
  options.reduce_model = a.reduce_model;
  options.fixed.mask = std::move(fixed);
  return options;
}

// The keyword arguments of ExtrapolationOptions, as the CLI's extrapolate flags.
struct ExtrapolationArgs {
  std::string fixed_motion, accuracy, solver;
  bool reuse_factorization;
  std::optional<double> tolerance, absolute_tolerance;
  std::optional<int> max_iterations, max_quasi_newton_iterations;
  int threads;
  py::object levels;
};

#define SHELLSPACE_EXTRAPOLATION_ARGS                                                                          \
  py::arg("fixed") = py::none(), py::arg("fixed_motion") = NameOf(ExtrapolationOptions().fixed.motion),         \
      py::arg("accuracy") = "default", py::arg("solver") = NameOf(ExtrapolationOptions().solver),              \
      py::arg("reuse_factorization") = ExtrapolationOptions().reuse_factorization,                            \
      py::arg("tolerance") = py::none(), py::arg("absolute_tolerance") = py::none(),                          \
      py::arg("max_iterations") = py::none(), py::arg("max_quasi_newton_iterations") = py::none(),            \
      py::arg("threads") = ExtrapolationOptions().num_threads,                                                \
      py::arg("levels") = LevelsValue(ExtrapolationOptions().levels), py::arg("progress") = py::none()

std::string ExtrapolationDoc() {
  const ExtrapolationOptions d;
  return "    fixed: vertex indices or a boolean mask of n entries.\n"
         "    fixed_motion: " + NamesDoc<FixedMotion>() + ": fixed vertices keep their place or continue\n"
         "        linearly (default '" + NameOf(d.fixed.motion) + "').\n"
         "    accuracy: preset of the tolerances, " + NamesDoc<Accuracy>() + ".\n"
         "    solver: " + NamesDoc<ExtrapolationSolver>() + " (default '" + NameOf(d.solver) + "').\n"
         "    reuse_factorization: lu: keep the LU while cheaper (default " +
         (d.reuse_factorization ? "True" : "False") + ").\n"
         "    tolerance: stop at |F|_inf <= this x |F(predictor)|_inf (default: the preset's; " +
         NumberDoc(d.relative_tolerance) + ").\n"
         "    absolute_tolerance: in F's units, mu * length (default: the preset's; " +
         NumberDoc(d.absolute_tolerance) + ").\n"
         "    max_iterations: Newton iterations per step (default: the preset's; " + std::to_string(d.max_iterations) +
         ").\n"
         "    max_quasi_newton_iterations: before handing over to Newton (default: the preset's; " +
         std::to_string(d.max_quasi_newton_iterations) + ").\n"
         "    threads: solver threads (default: the hardware threads, " + std::to_string(d.num_threads) + ").\n"
         "    levels: mesh levels of a multiresolution step, an integer in [1, " + std::to_string(kMaxLevels) +
         "] or 'auto'\n        (1; default 'auto'; shellspace/extrapolation.h).\n"
         "    progress: a callable receiving one line per step (default None).\n";
}

ExtrapolationOptions ToExtrapolationOptions(const ExtrapolationArgs& a, std::vector<bool> fixed) {
  ExtrapolationOptions options;
  ApplyAccuracy(ToEnum<Accuracy>(a.accuracy, "accuracy"), &options);
  options.solver = ToEnum<ExtrapolationSolver>(a.solver, "solver");
  options.fixed.mask = std::move(fixed);
  options.fixed.motion = ToEnum<FixedMotion>(a.fixed_motion, "fixed_motion");
  options.reuse_factorization = a.reuse_factorization;
  if (a.tolerance) options.relative_tolerance = *a.tolerance;
  if (a.absolute_tolerance) options.absolute_tolerance = *a.absolute_tolerance;
  if (a.max_iterations) options.max_iterations = *a.max_iterations;
  if (a.max_quasi_newton_iterations) options.max_quasi_newton_iterations = *a.max_quasi_newton_iterations;
  if (a.threads < 1) throw Error("threads: expected >= 1, got " + std::to_string(a.threads));
  options.num_threads = a.threads;
  options.levels = ToLevels(a.levels);
  return options;
}

void CheckSteps(int steps, const char* name = "steps") {
  if (steps < 1) throw Error(std::string(name) + ": expected >= 1, got " + std::to_string(steps));
}

// The validated inputs of a geodesic computation: two shapes of one topology, the
// material and the options, with what its summary names.
template <typename Options>
struct GeodesicCall {
  Topology topology;
  Positions first, second;
  Material material;
  Options options;
  std::string terms, solver, accuracy;
  internal::SummaryRun Run() const { return {topology, options.fixed.mask, material, terms, solver, accuracy, {}}; }
};

template <typename Options>
void PrepareShapes(GeodesicCall<Options>* call, const py::handle& first, const char* first_name,
                   const py::handle& second, const char* second_name, const py::object& F) {
  call->first = ToPositions(first, first_name);
  call->topology = ToTopology(F, static_cast<int>(call->first.rows()));
  call->second = ToShape(second, second_name, call->topology);
}

// The function interpolate and log bind: (A, B, F, steps, material, InterpolationArgs,
// progress) prepared into a call that `finish(call, steps)` computes.
template <typename Finish>
auto InterpolationFunction(Finish finish) {
  return [finish](const py::object& A, const py::object& B, const py::object& F, int steps, double mu, double lambda,
                  std::optional<double> bending_weight, std::optional<double> thickness, const std::string& terms,
                  const py::object& fixed, const std::string& accuracy, const std::string& solver,
                  const std::string& hessian, const std::string& linear_solver, const std::string& ordering,
                  const std::string& init, bool coarse_to_fine, int continuation, const py::object& levels,
                  std::optional<double> tolerance,
                  std::optional<double> absolute_tolerance, std::optional<int> max_iterations, double time_limit,
                  int threads, bool reduce_model, const py::object& progress) {
    CheckSteps(steps);
    GeodesicCall<InterpolationOptions> call;
    PrepareShapes(&call, A, "A", B, "B", F);
    call.material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
    call.options = ToInterpolationOptions({accuracy, solver, hessian, linear_solver, ordering, init, coarse_to_fine,
                                           continuation, levels, tolerance, absolute_tolerance, max_iterations,
                                           time_limit, threads, reduce_model},
                                          ToFixedMask(fixed, call.topology.num_vertices));
    call.options.progress = ProgressHook(progress);
    call.terms = terms;
    call.solver = solver;
    call.accuracy = accuracy;
    return finish(call, steps);
  };
}

// The function extrapolate and exp bind: (S0, SECOND, F, steps, material,
// ExtrapolationArgs, progress) -> (path, report) of `shoot` (Shoot or Exponential),
// SECOND named `second` in errors.
using ShootingSolve = Path (*)(const Topology&, const Positions&, const Positions&, int, const Material&,
                               const ExtrapolationOptions&, ShootingReport*);
auto ShootingFunction(const char* second, ShootingSolve shoot) {
  return [second, shoot](const py::object& S0, const py::object& S1, const py::object& F, int steps, double mu,
                          double lambda, std::optional<double> bending_weight, std::optional<double> thickness,
                          const std::string& terms, const py::object& fixed, const std::string& fixed_motion,
                          const std::string& accuracy, const std::string& solver, bool reuse_factorization,
                          std::optional<double> tolerance, std::optional<double> absolute_tolerance,
                          std::optional<int> max_iterations, std::optional<int> max_quasi_newton_iterations,
                          int threads, const py::object& levels, const py::object& progress) {
    CheckSteps(steps);
    GeodesicCall<ExtrapolationOptions> call;
    PrepareShapes(&call, S0, "S0", S1, second, F);
    call.material = ToMaterial(mu, lambda, bending_weight, thickness, terms, false);
    call.options = ToExtrapolationOptions({fixed_motion, accuracy, solver, reuse_factorization, tolerance,
                                           absolute_tolerance, max_iterations, max_quasi_newton_iterations, threads,
                                           levels},
                                          ToFixedMask(fixed, call.topology.num_vertices));
    call.options.progress = ProgressHook(progress);
    call.terms = terms;
    call.solver = solver;
    call.accuracy = accuracy;
    ShootingReport report;
    const Path path = Released(
        [&] { return shoot(call.topology, call.first, call.second, steps, call.material, call.options, &report); });
    return py::make_tuple(ToList(path), ToPython(internal::ShootingSummaryJson(report, call.options, call.Run())));
  };
}

}  // namespace

void RegisterGeodesics(py::module_& m) {
  m.def(
      "interpolate", InterpolationFunction([](const GeodesicCall<InterpolationOptions>& c, int steps) {
        InterpolationReport report;
        const Path path = Released(
            [&] { return Interpolate(c.topology, c.first, c.second, steps, c.material, c.options, &report); });
        return py::make_tuple(ToList(path), ToPython(internal::InterpolationSummaryJson(steps, report, c.Run())));
      }),
      py::arg("A"), py::arg("B"), py::arg("F"), py::arg("steps"), py::kw_only(), SHELLSPACE_MATERIAL_ARGS,
      SHELLSPACE_INTERPOLATION_ARGS,
      ("interpolate(A, B, F, steps, *, ...) -> (path, report)\n\n"
       "The discrete geodesic s_0 = A, ..., s_K = B (K = steps) minimizing the path energy\n"
       "E = K sum_k W[s_{k-1}, s_k] over the inner shapes (shellspace/interpolation.h). Releases the\n"
       "GIL; Ctrl-C stops it between iterations (KeyboardInterrupt).\n\n"
       "Args:\n"
       "    A, B: n x 3 float arrays of one connectivity F (m x 3 integers); steps: K >= 1.\n" +
       MaterialDoc() + InterpolationDoc() +
       "\nReturns path, a list of K + 1 new n x 3 float64 arrays, and the summary dict of\n"
       "`shellspace interpolate` (path_energy, length, steps: dissipation K^2 W per step, converged,\n"
       "termination, message, el_residual, ...; files empty). A solve that does not converge returns\n"
       "its last path with report['converged'] False.")
          .c_str());
  m.def(
      "log", InterpolationFunction([](const GeodesicCall<InterpolationOptions>& c, int steps) {
        InterpolationReport report;
        Path path;
        const Positions v = Released(
            [&] { return Logarithm(c.topology, c.first, c.second, steps, c.material, c.options, &report, &path); });
        return py::make_tuple(ToArray(v), ToList(path),
                              ToPython(internal::InterpolationSummaryJson(steps, report, c.Run())));
      }),
      py::arg("A"), py::arg("B"), py::arg("F"), py::arg("steps"), py::kw_only(), SHELLSPACE_MATERIAL_ARGS,
      SHELLSPACE_INTERPOLATION_ARGS,
      ("log(A, B, F, steps, *, ...) -> (velocity, path, report)\n\n"
       "The discrete logarithm Log_A(B) = K (s_1 - s_0) of the K-step discrete geodesic from A to B\n"
       "(shellspace/extrapolation.h), n x 3 (units of length): exp(A, velocity, F, K) returns B up to\n"
       "the solvers' tolerances and a rigid motion. Arguments as interpolate:\n" +
       MaterialDoc() + InterpolationDoc() +
       "\nReturns the velocity, the geodesic (K + 1 arrays) and interpolate's report.")
          .c_str());
  m.def(
      "extrapolate", ShootingFunction("S1", &Shoot),
      py::arg("S0"), py::arg("S1"), py::arg("F"), py::arg("steps"), py::kw_only(), SHELLSPACE_MATERIAL_ARGS,
      SHELLSPACE_EXTRAPOLATION_ARGS,
      ("extrapolate(S0, S1, F, steps, *, ...) -> (path, report)\n\n"
       "Shoots a discrete geodesic from the pair (s_0, s_1) = (S0, S1) by N = steps extrapolation\n"
       "steps, each solving d2 W[s_{k-1}, s_k] + d1 W[s_k, s_{k+1}] = 0 for s_{k+1}\n"
       "(shellspace/extrapolation.h). Releases the GIL; Ctrl-C stops it between steps.\n\n"
       "Args:\n"
       "    S0, S1: n x 3 float arrays of one connectivity F (m x 3 integers); steps: N >= 1.\n" +
       MaterialDoc() + ExtrapolationDoc() +
       "\nReturns path, s_0 .. s_{N+1} (stopping after a step that does not converge), and the summary\n"
       "dict of `shellspace extrapolate` (steps with W[s_{k-1}, s_k] and the solves, initial,\n"
       "converged, ...; files empty).")
          .c_str());
  m.def(
      "exp", ShootingFunction("velocity", &Exponential),
      py::arg("S0"), py::arg("velocity"), py::arg("F"), py::arg("steps"), py::kw_only(), SHELLSPACE_MATERIAL_ARGS,
      SHELLSPACE_EXTRAPOLATION_ARGS,
      ("exp(S0, velocity, F, steps, *, ...) -> (path, report)\n\n"
       "The discrete exponential map Exp_{S0}(velocity) with K = steps: s_1 = S0 + velocity / K, then\n"
       "K - 1 extrapolation steps; path[-1] = s_K is the map's value. velocity is n x 3 (units of\n"
       "length). Arguments as extrapolate:\n" +
       MaterialDoc() + ExtrapolationDoc() + "\nReturns path (s_0 .. s_K) and extrapolate's report.")
          .c_str());
}

}  // namespace python
}  // namespace shellspace
