// Internal: the JSON summaries of the computations, one builder per computation, shared
// by the command-line tool (its summary.json and --json) and the Python module (its
// report dicts), so that both name every result by the same keys (docs/cli.md).
//
// Each builder takes the computation's report and the settings a summary names
// (SummaryRun: the terms, solver and accuracy names as the user gave them, the files
// written, the fixed mask and the material); nothing is computed but the derived
// quantities the summaries show (dissipation per step, relative holonomy, ...).
#ifndef SHELLSPACE_SRC_IO_SUMMARY_JSON_H_
#define SHELLSPACE_SRC_IO_SUMMARY_JSON_H_

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "shellspace/distances.h"
#include "shellspace/eigenmodes.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/extrapolation.h"
#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/mean.h"
#include "shellspace/path_energy.h"
#include "shellspace/pga.h"
#include "shellspace/spline.h"
#include "shellspace/topology.h"
#include "shellspace/transport.h"

namespace shellspace {
namespace internal {

// The settings of a run that its summary names.
struct SummaryRun {
  const Topology& topology;
  const std::vector<bool>& fixed;  // the fixed mask (empty: none)
  const Material& material;        // as used (eta = 0 for membrane only)
  std::string terms = "both";      // both | membrane | bending
  std::string solver;              // the solver's name (names.h)
  std::string accuracy = "default";
  std::vector<std::string> files;  // the files written (none: empty)
};

// {"membrane", "bending", "total"} of an energy split.
nlohmann::json EnergyJson(const EnergySplit& energy);
// {"variables", "vertices", "membrane_blocks", "bending_blocks"}.
nlohmann::json ModelSizeJson(const ModelSize& size);
// The process's peak resident memory so far, in MB.
double PeakMemoryMegabytes();
// The keys every solving command shares: peak_memory_mb, vertices, faces,
// fixed_vertices (count in the mask) and material {mu, lambda, bending_weight}.
nlohmann::json ProblemJson(const Topology& topology, const std::vector<bool>& fixed, const Material& material);

// energy: {membrane, bending, total, vertices, faces, terms, model}; `membrane` and
// `bending` say which terms were evaluated (the model's block counts).
nlohmann::json EnergySummaryJson(const Topology& topology, const EnergySplit& energy, const std::string& terms,
                                 bool membrane, bool bending);

// interpolate: the geodesic of `num_steps` steps, its dissipation K^2 W per step.
nlohmann::json InterpolationSummaryJson(int num_steps, const InterpolationReport& report, const SummaryRun& run);

// extrapolate (and the Python module's exp): a shot path, step by step.
nlohmann::json ShootingSummaryJson(const ShootingReport& report, const ExtrapolationOptions& options,
                                   const SummaryRun& run);

// What every Schild's-ladder summary has (transport, each combine method, holonomy):
// settings, the rungs' solves, W[base_end, transported], convergence, timing.
nlohmann::json LadderSummaryJson(const TransportOptions& options, const TransportResult& result,
                                 const Positions& base_end, const SummaryRun& run);
// transport: the ladder's keys and the base geodesic's.
nlohmann::json TransportSummaryJson(const TransportOptions& options, int num_rungs,
                                    const InterpolationReport& base_report, const Positions& base_end,
                                    const TransportResult& result, const Positions& base_shape,
                                    const Positions& variation_shape, const SummaryRun& run);
// holonomy: the ladder's keys and the holonomy's distances.
nlohmann::json HolonomySummaryJson(const TransportOptions& options, int num_edge_steps, const Positions& v0,
                                   const HolonomyResult& result, const SummaryRun& run);
// combine: one method's entry of the summary's "methods": the ladder's keys and
// W[s, s'''] (energy_from_s), and its file (run.files' first; "" for none).
nlohmann::json CombineMethodJson(const TransportOptions& options, const CombineResult& result, const Positions& s,
                                 const SummaryRun& run);
// triangle: edge lengths, vertex distances and Stewart's comparison at every edge point.
nlohmann::json TriangleSummaryJson(int num_edge_steps, int num_spoke_steps, const TriangleResult& result,
                                   const SummaryRun& run);

// modes: the eigenvalues with the files of the modes (`mode_files`, one per mode, ""
// where none was written), the problem solved and its cost. (The shot along a mode
// is added by the tool.)
nlohmann::json ModesSummaryJson(const Eigenmodes& modes, const EigenmodeOptions& options,
                                const std::vector<std::string>& mode_files, const std::string& hessian,
                                const SummaryRun& run);

// mean: the elastic average (`geodesic` false) or the geodesic mean of `num_steps`
// steps; `inputs` names the shapes (their files), `initial_mean_given` whether the
// start was given (elastic average).
nlohmann::json MeanSummaryJson(bool geodesic, int num_steps, const MeanReport& report,
                               const std::vector<std::string>& inputs, bool initial_mean_given,
                               const SummaryRun& run);

// project: a shape's coefficients in the first `num_modes` modes of `model` and its
// reconstruction's error; `shape` and `model_folder` name the inputs.
nlohmann::json ProjectionSummaryJson(const PgaModel& model, int num_modes, const Projection& projection,
                                     const std::string& shape, const std::string& model_folder,
                                     const std::vector<std::string>& files);

// distances: the matrices (rows), every pair's solve, the pairs that did not converge
// ("unconverged": from, to, el_residual), the workers; `shapes` names the inputs (their
// files).
nlohmann::json DistancesSummaryJson(const DistanceMatrixOptions& options, const DistanceMatrix& matrix,
                                    const std::vector<std::string>& shapes, const SummaryRun& run);

// pga: the variances, explained fractions, rank, the principal geodesics' entries
// (`principal`, built by the caller with the files it wrote), every logarithm's solve
// and, at the geodesic mean (`base` "geodesic mean"), the mean's; `shapes` names the
// inputs. `converged` and `message` are the whole run's.
nlohmann::json PgaSummaryJson(int num_steps, const std::string& base, const GeodesicPgaResult& result,
                              const nlohmann::json& principal, const std::vector<std::string>& shapes,
                              bool converged, const std::string& message, const SummaryRun& run);
// One entry of PgaSummaryJson's principal geodesics: mode j (0-based) at `multiples`.
nlohmann::json PrincipalGeodesicJson(const PgaModel& model, int mode, const std::vector<double>& multiples,
                                     const std::vector<std::string>& files);

// spline: the key frames (`names`, their files, at their indices), F and the
// piecewise geodesic's, per-step dissipation and per-shape acceleration, the solve.
nlohmann::json SplineSummaryJson(bool periodic, int num_steps, const SplineKeyFrames& key_frames,
                                 const std::vector<std::string>& names, const SplineReport& report,
                                 const SummaryRun& run);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_IO_SUMMARY_JSON_H_
