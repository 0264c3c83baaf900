// The JSON summaries of the computations (summary_json.h).
#include "io/summary_json.h"

#include <sys/resource.h>

#include <algorithm>
#include <cmath>

#include "shellspace/names.h"

namespace shellspace {
namespace internal {

nlohmann::json EnergyJson(const EnergySplit& energy) {
  return {{"membrane", energy.membrane}, {"bending", energy.bending}, {"total", energy.total}};
}

nlohmann::json ModelSizeJson(const ModelSize& size) {
  return {{"variables", size.variables},
          {"vertices", size.vertices},
          {"membrane_blocks", size.membrane_blocks},
          {"bending_blocks", size.bending_blocks}};
}

double PeakMemoryMegabytes() {
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  return usage.ru_maxrss / 1024.0;  // kilobytes on Linux
}

namespace {

nlohmann::json MaterialJson(const Material& material) {
  return {{"mu", material.mu}, {"lambda", material.lambda}, {"bending_weight", material.bending_weight}};
}

// How a solve ended.
nlohmann::json OutcomeJson(bool converged, Termination termination, const std::string& message) {
  return {{"converged", converged}, {"termination", NameOf(termination)}, {"message", message}};
}

}  // namespace

nlohmann::json ProblemJson(const Topology& topology, const std::vector<bool>& fixed, const Material& material) {
  return {{"peak_memory_mb", PeakMemoryMegabytes()},
          {"vertices", topology.num_vertices},
          {"faces", topology.num_faces()},
          {"fixed_vertices", std::count(fixed.begin(), fixed.end(), true)},
          {"material", MaterialJson(material)}};
}

nlohmann::json EnergySummaryJson(const Topology& topology, const EnergySplit& energy, const std::string& terms,
                                 bool membrane, bool bending) {
  // Elements evaluated per term, next to the full model's.
  const int faces = topology.num_faces(), hinges = static_cast<int>(topology.hinges.size());
  return {{"membrane", energy.membrane},
          {"bending", energy.bending},
          {"total", energy.total},
          {"vertices", topology.num_vertices},
          {"faces", faces},
          {"terms", terms},
          {"model",
           {{"modelled", {{"membrane_blocks", membrane ? faces : 0}, {"bending_blocks", bending ? hinges : 0}}},
            {"full", {{"membrane_blocks", faces}, {"bending_blocks", hinges}}}}}};
}

nlohmann::json InterpolationSummaryJson(int num_steps, const InterpolationReport& report, const SummaryRun& run) {
  const int K = num_steps;
  nlohmann::json steps = nlohmann::json::array();
  for (const EnergySplit& w : report.steps) {
    // Dissipation of step k: K^2 W[s_{k-1}, s_k], constant along a geodesic.
    steps.push_back({{"membrane", K * K * w.membrane}, {"bending", K * K * w.bending}, {"total", K * K * w.total}});
  }
  nlohmann::json summary = {
          {"steps_K", K},
          {"path_energy", report.path_energy},
          {"length", report.length},
          {"steps", steps},
          {"iterations", report.iterations},
          {"el_residual", report.el_residual},
          {"initial_el_residual", report.initial_el_residual},
          {"seconds", report.seconds},
          {"seconds_split",
           {{"derivatives", report.seconds_derivatives},
            {"linear_solves", report.seconds_linear_solves},
            {"line_search", report.seconds_line_search}}},
          {"coarse_iterations", report.coarse_iterations},
          {"terms", run.terms},
          {"solver", run.solver},
          {"accuracy", run.accuracy},
          {"model", {{"modelled", ModelSizeJson(report.modelled)}, {"full", ModelSizeJson(report.full)}}},
          {"files", run.files}};
  // Multiresolution only (a single-level summary is unchanged): levels[0] the input mesh.
  if (!report.levels.empty()) {
    nlohmann::json levels = nlohmann::json::array();
    for (const InterpolationReport::Level& level : report.levels)
      levels.push_back({{"vertices", level.vertices},
                        {"iterations", level.iterations},
                        {"coarse_iterations", level.coarse_iterations},
                        {"initial_el_residual", level.initial_el_residual},
                        {"el_residual", level.el_residual},
                        {"tolerance", level.tolerance},
                        {"converged", level.converged},
                        {"seconds", level.seconds}});
    summary["levels"] = levels;
    summary["seconds_hierarchy"] = report.seconds_hierarchy;
  }
  summary.update(OutcomeJson(report.converged, report.termination, report.message));
  summary.update(ProblemJson(run.topology, run.fixed, run.material));
  return summary;
}

nlohmann::json ShootingSummaryJson(const ShootingReport& report, const ExtrapolationOptions& options,
                                   const SummaryRun& run) {
  nlohmann::json steps = nlohmann::json::array();
  for (const ShootingStep& step : report.steps) {
    steps.push_back({{"shape", step.shape},
                     {"membrane", step.energy.membrane},
                     {"bending", step.energy.bending},
                     {"total", step.energy.total},
                     {"iterations", step.solve.iterations},
                     {"factorizations", step.solve.factorizations},
                     {"krylov_iterations", step.solve.krylov_iterations},
                     {"fallback", step.solve.fallback},
                     {"residual", step.solve.residual},
                     {"initial_residual", step.solve.initial_residual},
                     {"tolerance", step.solve.tolerance},
                     {"converged", step.solve.converged},
                     {"termination", NameOf(step.solve.termination)},
                     {"seconds", step.solve.seconds},
                     {"seconds_split",
                      {{"evaluation", step.solve.seconds_derivatives},
                       {"linear_solver", step.solve.seconds_linear_solves}}}});
    // Multiresolution only (a single-level step's entry is unchanged): levels[0] the
    // input mesh's step, and where it started.
    if (!step.solve.levels.empty()) {
      nlohmann::json levels = nlohmann::json::array();
      for (const ExtrapolationReport::Level& level : step.solve.levels)
        levels.push_back({{"vertices", level.vertices},
                          {"iterations", level.iterations},
                          {"residual", level.residual},
                          {"tolerance", level.tolerance},
                          {"converged", level.converged},
                          {"seconds", level.seconds}});
      nlohmann::json& entry = steps.back();
      entry["levels"] = levels;
      entry["prolonged_start"] = step.solve.prolonged_start;
      entry["start_fallback"] = step.solve.start_fallback;
      entry["start_residual"] = step.solve.start_residual;
      entry["seconds_hierarchy"] = step.solve.seconds_hierarchy;
    }
  }
  nlohmann::json summary = {
          {"steps", steps},
          {"initial", EnergyJson(report.initial_energy)},
          {"seconds", report.seconds},
          {"terms", run.terms},
          {"solver", run.solver},
          {"accuracy", run.accuracy},
          {"reuse_factorization", options.reuse_factorization},
          {"fixed_motion", NameOf(options.fixed.motion)},
          {"model", {{"modelled", ModelSizeJson(report.modelled)}, {"full", ModelSizeJson(report.full)}}},
          {"files", run.files}};
  summary.update(OutcomeJson(report.converged, report.termination, report.message));
  summary.update(ProblemJson(run.topology, run.fixed, run.material));
  return summary;
}

namespace {

nlohmann::json RungsJson(const TransportResult& r) {
  nlohmann::json rungs = nlohmann::json::array();
  for (const ParallelogramReport& p : r.rungs) {
    nlohmann::json extrapolation = nlohmann::json::array();
    for (const ExtrapolationReport& e : p.extrapolation)
      extrapolation.push_back({{"iterations", e.iterations}, {"residual", e.residual}, {"seconds", e.seconds}});
    rungs.push_back({{"converged", p.converged},
                     {"termination", NameOf(p.termination)},
                     {"seconds", p.seconds},
                     {"diagonal",
                      {{"iterations", p.diagonal.iterations + p.diagonal.coarse_iterations},
                       {"el_residual", p.diagonal.el_residual},
                       {"path_energy", p.diagonal.path_energy},
                       {"seconds", p.diagonal.seconds}}},
                     {"half",
                      {{"iterations", p.half.iterations + p.half.coarse_iterations},
                       {"el_residual", p.half.el_residual},
                       {"seconds", p.half.seconds}}},
                     {"extrapolation", extrapolation}});
  }
  return rungs;
}

}  // namespace

nlohmann::json LadderSummaryJson(const TransportOptions& options, const TransportResult& r, const Positions& base_end,
                                 const SummaryRun& run) {
  nlohmann::json summary = {
          {"steps_K", options.num_steps},
          {"epsilon", r.epsilon},
          {"epsilon_automatic", !options.epsilon.has_value()},
          {"epsilon_error_estimate", std::isnan(r.epsilon_error) ? nlohmann::json() : nlohmann::json(r.epsilon_error)},
          {"epsilon_trial_rungs", r.epsilon_trials},
          {"rungs", RungsJson(r)},
          {"transported_energy", EnergyJson(ElasticEnergy(run.topology, base_end, r.shape, run.material))},
          {"max_displacement", r.variation.rowwise().norm().maxCoeff()},
          {"seconds", r.seconds},
          {"solver", run.solver},
          {"accuracy", run.accuracy}};
  summary.update(OutcomeJson(r.converged, r.termination, r.message));
  summary.update(ProblemJson(run.topology, run.fixed, run.material));
  return summary;
}

nlohmann::json TransportSummaryJson(const TransportOptions& options, int num_rungs,
                                    const InterpolationReport& base_report, const Positions& base_end,
                                    const TransportResult& result, const Positions& base_shape,
                                    const Positions& variation_shape, const SummaryRun& run) {
  nlohmann::json summary = LadderSummaryJson(options, result, base_end, run);
  summary["num_rungs"] = num_rungs;
  summary["base_path_energy"] = base_report.path_energy;
  summary["base_seconds"] = base_report.seconds;
  summary["variation_energy"] = EnergyJson(ElasticEnergy(run.topology, base_shape, variation_shape, run.material));
  summary["files"] = run.files;
  summary["converged"] = base_report.converged && result.converged;  // the base geodesic's too
  return summary;
}

nlohmann::json HolonomySummaryJson(const TransportOptions& options, int num_edge_steps, const Positions& v0,
                                   const HolonomyResult& h, const SummaryRun& run) {
  nlohmann::json summary = LadderSummaryJson(options, h.transport, v0, run);
  summary["edge_steps"] = num_edge_steps;
  summary["holonomy_l2"] = h.distance;
  summary["variation_l2"] = h.variation_norm;
  summary["relative_holonomy"] = h.distance / h.variation_norm;
  summary["files"] = run.files;
  return summary;
}

nlohmann::json CombineMethodJson(const TransportOptions& options, const CombineResult& r, const Positions& s,
                                 const SummaryRun& run) {
  nlohmann::json summary = LadderSummaryJson(options, r.transport, r.base.back(), run);
  summary["energy_from_s"] = EnergyJson(ElasticEnergy(run.topology, s, r.transport.shape, run.material));
  summary["file"] = run.files.empty() ? "" : run.files.front();
  return summary;
}

nlohmann::json TriangleSummaryJson(int num_edge_steps, int num_spoke_steps, const TriangleResult& t,
                                   const SummaryRun& run) {
  nlohmann::json points = nlohmann::json::array();
  for (const TriangleEdgePoint& p : t.points)
    points.push_back({{"edge", p.edge}, {"t", p.t}, {"distance", p.distance}, {"flat", p.flat},
                      {"excess", p.distance - p.flat}});
  nlohmann::json summary = {{"edge_steps", num_edge_steps},
                            {"spoke_steps", num_spoke_steps},
                            {"edge_lengths", t.edge_lengths},
                            {"vertex_distances", t.vertex_distances},
                            {"objective", t.objective},
                            {"points", points},
                            {"seconds", t.seconds},
                            {"solver", run.solver},
                            {"accuracy", run.accuracy},
                            {"files", run.files}};
  summary.update(OutcomeJson(t.converged, t.termination, t.message));
  summary.update(ProblemJson(run.topology, run.fixed, run.material));
  return summary;
}

nlohmann::json ModesSummaryJson(const Eigenmodes& e, const EigenmodeOptions& options,
                                const std::vector<std::string>& mode_files, const std::string& hessian,
                                const SummaryRun& run) {
  nlohmann::json modes = nlohmann::json::array();
  for (int i = 0; i < static_cast<int>(e.values.size()); ++i)
    modes.push_back({{"eigenvalue", e.values[i]}, {"file", i < static_cast<int>(mode_files.size()) ? mode_files[i] : ""}});
  return {{"modes", modes},
          {"rigid_eigenvalues",
           std::vector<double>(e.rigid_values.data(), e.rigid_values.data() + e.rigid_values.size())},
          {"problem", options.generalized ? "generalized: G v = lambda M v, lumped areas" : "plain: G v = lambda v"},
          {"metric", "G = 1/2 d_2^2 W[s, s]"},
          {"hessian", hessian},
          {"accuracy", run.accuracy},
          {"shift", e.shift},
          {"restarts", e.iterations},
          {"operations", e.operations},
          {"seconds", e.seconds},
          {"vertices", run.topology.num_vertices},
          {"material", MaterialJson(run.material)},
          {"converged", true},  // (MetricEigenmodes throws where Spectra does not converge)
          {"files", run.files}};
}

nlohmann::json MeanSummaryJson(bool geodesic, int num_steps, const MeanReport& report,
                               const std::vector<std::string>& inputs_named, bool initial_mean_given,
                               const SummaryRun& run) {
  nlohmann::json inputs = nlohmann::json::array();
  for (std::size_t i = 0; i < report.weights.size(); ++i)
    inputs.push_back({{"file", i < inputs_named.size() ? inputs_named[i] : ""},
                      {"weight", report.weights[i]},
                      {"energy", report.energies[i]}});
  nlohmann::json summary = {{"mean", geodesic ? "geodesic" : "elastic"},
                            {"objective", report.objective},
                            {"iterations", report.iterations},
                            {"el_residual", report.el_residual},
                            {"initial_el_residual", report.initial_el_residual},
                            {"tolerance", report.tolerance},
                            {"seconds", report.seconds},
                            {"inputs", inputs},
                            {"accuracy", run.accuracy},
                            {"terms", run.terms},
                            {"files", run.files}};
  if (geodesic) {
    summary["steps_K"] = num_steps;
    summary["elastic_average_iterations"] = report.elastic_average_iterations;
    summary["coarse_iterations"] = report.coarse_iterations;
  } else {
    summary["start"] = report.start_index >= 0 && report.start_index < static_cast<int>(inputs_named.size())
                           ? nlohmann::json(inputs_named[report.start_index])
                           : nlohmann::json(initial_mean_given ? "given" : "average");
  }
  summary.update(OutcomeJson(report.converged, report.termination, report.message));
  summary.update(ProblemJson(run.topology, run.fixed, run.material));
  return summary;
}

nlohmann::json ProjectionSummaryJson(const PgaModel& model, int modes, const Projection& p, const std::string& shape,
                                     const std::string& model_folder, const std::vector<std::string>& files) {
  Eigen::VectorXd in_sigmas(modes);
  for (int j = 0; j < modes; ++j) in_sigmas(j) = p.coefficients(j) / std::sqrt(model.variances(j));
  return {{"shape", shape},
          {"model", model_folder},
          {"modes", modes},
          {"coefficients", std::vector<double>(p.coefficients.data(), p.coefficients.data() + modes)},
          {"coefficients_in_sigmas", std::vector<double>(in_sigmas.data(), in_sigmas.data() + modes)},
          {"error", p.error},
          {"error_definition", "W[shape, reconstruction]"},
          {"aligned_rms_distance", p.aligned_rms},
          {"log_norm", p.log_norm},
          {"residual_norm", p.residual_norm},
          {"logarithm",
           {{"path_energy", p.logarithm.path_energy},
            {"iterations", p.logarithm.iterations},
            {"el_residual", p.logarithm.el_residual},
            {"converged", p.logarithm.converged},
            {"seconds", p.logarithm.seconds}}},
          {"exponential", {{"converged", p.exponential.converged}, {"seconds", p.exponential.seconds}}},
          {"converged", p.converged},
          {"message", p.message},
          {"seconds", p.logarithm.seconds + p.exponential.seconds},
          {"files", files}};
}

namespace {

nlohmann::json Rows(const Eigen::MatrixXd& matrix) {
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < matrix.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index j = 0; j < matrix.cols(); ++j) row.push_back(matrix(i, j));
    rows.push_back(row);
  }
  return rows;
}

nlohmann::json Vector(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

}  // namespace

nlohmann::json DistancesSummaryJson(const DistanceMatrixOptions& options, const DistanceMatrix& d,
                                    const std::vector<std::string>& shapes, const SummaryRun& run) {
  nlohmann::json pairs = nlohmann::json::array();
  nlohmann::json unconverged = nlohmann::json::array();
  for (const DistancePair& p : d.pairs) {
    pairs.push_back({{"from", p.from},
                     {"to", p.to},
                     {"energy", p.energy},
                     {"distance", p.distance},
                     {"length", p.length},
                     {"converged", p.converged},
                     {"termination", NameOf(p.termination)},
                     {"message", p.message},
                     {"iterations", p.iterations},
                     {"coarse_iterations", p.coarse_iterations},
                     {"el_residual", p.el_residual},
                     {"seconds", p.seconds}});
    if (!p.converged) unconverged.push_back({{"from", p.from}, {"to", p.to}, {"el_residual", p.el_residual}});
  }
  nlohmann::json summary = {{"steps_K", options.num_steps},
                            {"both_directions", options.both_directions},
                            {"shapes", shapes},
                            {"energies", Rows(d.energies)},
                            {"distances", Rows(d.distances)},
                            {"lengths", Rows(d.lengths)},
                            {"pairs", pairs},
                            {"converged", d.converged},
                            {"unconverged", unconverged},
                            {"seconds", d.seconds},
                            {"workers", d.num_workers},
                            {"threads_per_pair", options.interpolation.num_threads},
                            {"terms", run.terms},
                            {"accuracy", run.accuracy},
                            {"files", run.files}};
  if (options.both_directions) {
    summary["asymmetry"] = d.asymmetry;
    summary["pair_asymmetry"] = Rows(d.pair_asymmetry);
  }
  summary.update(ProblemJson(run.topology, run.fixed, run.material));
  return summary;
}

nlohmann::json PrincipalGeodesicJson(const PgaModel& model, int mode, const std::vector<double>& multiples,
                                     const std::vector<std::string>& files) {
  return {{"mode", mode + 1}, {"variance", model.variances(mode)}, {"sigma_multiples", multiples}, {"files", files}};
}

nlohmann::json PgaSummaryJson(int num_steps, const std::string& base, const GeodesicPgaResult& result,
                              const nlohmann::json& principal, const std::vector<std::string>& shapes,
                              bool converged, const std::string& message, const SummaryRun& run) {
  const PgaModel& model = result.model;
  const PgaReport& report = result.report;
  const Eigen::VectorXd explained = model.ExplainedFractions();
  nlohmann::json logs = nlohmann::json::array();
  for (std::size_t i = 0; i < report.logarithms.size(); ++i) {
    const LogarithmInfo& info = report.logarithms[i];
    logs.push_back({{"shape", i < shapes.size() ? shapes[i] : ""},
                    {"weight", model.weights[i]},
                    {"path_energy", info.path_energy},
                    {"norm", info.norm},
                    {"iterations", info.iterations},
                    {"coarse_iterations", info.coarse_iterations},
                    {"el_residual", info.el_residual},
                    {"converged", info.converged},
                    {"warm_started", info.warm_started},
                    {"seconds", info.seconds}});
  }
  Eigen::VectorXd cumulative = explained;
  for (int j = 1; j < cumulative.size(); ++j) cumulative(j) += cumulative(j - 1);
  nlohmann::json summary = {{"steps_K", num_steps},
                            {"base", base},
                            {"shapes", static_cast<int>(report.logarithms.size())},
                            {"weights", model.weights},
                            {"variances", Vector(model.variances)},
                            {"explained_fractions", Vector(explained)},
                            {"cumulative_explained", Vector(cumulative)},
                            {"rank", model.num_modes()},
                            {"principal_geodesics", principal},
                            {"logarithms", logs},
                            {"workers", report.workers},
                            {"converged", converged},
                            {"message", message},
                            {"seconds", report.seconds},
                            {"seconds_logarithms", report.seconds_logarithms},
                            {"terms", run.terms},
                            {"accuracy", run.accuracy},
                            {"files", run.files}};
  if (base == "geodesic mean") {
    const MeanReport& mean = result.mean_report;
    summary["mean"] = {{"objective", mean.objective},
                       {"iterations", mean.iterations},
                       {"elastic_average_iterations", mean.elastic_average_iterations},
                       {"el_residual", mean.el_residual},
                       {"energies", mean.energies},
                       {"converged", mean.converged},
                       {"termination", NameOf(mean.termination)},
                       {"message", mean.message},
                       {"seconds", mean.seconds}};
    summary["seconds"] = mean.seconds + report.seconds;
  }
  summary.update(ProblemJson(run.topology, run.fixed, run.material));
  return summary;
}

nlohmann::json SplineSummaryJson(bool periodic, int num_steps, const SplineKeyFrames& keys,
                                 const std::vector<std::string>& names, const SplineReport& report,
                                 const SummaryRun& run) {
  nlohmann::json key_frames = nlohmann::json::array();
  for (std::size_t i = 0; i < keys.indices.size(); ++i)
    key_frames.push_back({{"file", i < names.size() ? names[i] : ""}, {"index", keys.indices[i]}});
  nlohmann::json summary = {{"spline", periodic ? "periodic" : "open"},
                            {"steps_K", num_steps},
                            {"key_frames", key_frames},
                            {"spline_energy", report.spline_energy},
                            {"piecewise_spline_energy", report.piecewise_spline_energy},
                            {"dissipation", report.dissipation},
                            {"acceleration", report.acceleration},
                            {"converged", report.converged},
                            {"termination", NameOf(report.termination)},
                            {"message", report.message},
                            {"iterations", report.iterations},
                            {"cg_iterations", report.cg_iterations},
                            {"evaluations", report.evaluations},
                            {"midpoint_iterations", report.midpoint_iterations},
                            {"geodesic_iterations", report.geodesic_iterations},
                            {"residual", report.residual},
                            {"initial_residual", report.initial_residual},
                            {"tolerance", report.tolerance},
                            {"seconds", report.seconds},
                            {"seconds_initialization", report.seconds_initialization},
                            {"seconds_direction", report.seconds_direction},
                            {"seconds_line_search", report.seconds_line_search},
                            {"seconds_gradient", report.seconds_gradient},
                            {"accuracy", run.accuracy},
                            {"terms", run.terms},
                            {"files", run.files}};
  summary.update(ProblemJson(run.topology, run.fixed, run.material));
  return summary;
}

}  // namespace internal
}  // namespace shellspace
