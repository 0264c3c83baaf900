// shellspace/pga.h
//
// Principal geodesic analysis (PGA) of a collection of shapes s_1 .. s_n of one
// connectivity at a base point m (the geodesic mean, mean.h, or any given shape),
// projection of shapes onto its modes, and the model that describes the collection
// (conventions docs/energies.md, method docs/collections.md).
//
//  - Logarithms: v_i = Log_m(s_i) = K (q_1 - m), q_1 the first inner shape of the
//    K-step discrete geodesic m = q_0, q_1, ..., q_K = s_i (from m to s_i, so W is
//    always evaluated with m, not s_i, undeformed in the first step). q_1 is fixed by
//    the geodesic only up to a rigid motion; without fixed vertices it is rigidly
//    aligned onto m first (Kabsch, weighted by m's lumped vertex areas), a gauge choice
//    that changes no metric product and makes v_i free of a rigid part to first order,
//    so that modes do not depend on where the solver placed q_1 or how the inputs are
//    moved rigidly. Exp_m(v_i) then returns s_i up to a rigid motion.
//  - Metric and covariance: g_m(u, w) = u^T G w with G = 1/2 Hess_2 W[m, .] at m
//    (MetricMatrix, metric.h). The Gram matrix is Gram_ij = g_m(v_i, v_j) (n x n). With
//    the normalized weights a_i (A = diag(a)), the covariance operator
//    C = sum_i a_i v_i g_m(v_i, .) (the second moment at m; at the geodesic mean the
//    weighted logarithms nearly cancel, so it is the covariance) has its non-zero
//    eigenvalues and eigenvectors in span(v_i): those of S = A^{1/2} Gram A^{1/2},
//    S b_j = lambda_j b_j (Eigen's SelfAdjointEigenSolver), u_j = V A^{1/2} b_j /
//    sqrt(lambda_j), so g_m(u_j, u_k) = delta_jk and lambda_j = sum_i a_i g_m(v_i, u_j)^2
//    is the variance along u_j (units: mu length^2, like an energy). Explained fraction:
//    lambda_j / sum_k lambda_k.
//  - Rank: the modes kept are those with lambda_j > rank_tolerance * lambda_1, at most
//    max_modes. The n logarithms at the mean of n shapes span n - 1 directions up to
//    the time discretization: the geodesic mean's pipeline keeps n - 1, and the n-th
//    direction's variance, the residual of the discrete mean's optimality, falls as
//    1/K^2. At another base point all n directions are kept, and projecting a training
//    shape onto all of them reconstructs it to the solvers' tolerance. Infinitesimal
//    rigid motions are the kernel of G, so the Gram matrix ignores them and a mode has
//    no rigid part beyond what the aligned logarithms carry.
//  - Principal geodesics: Exp_m(t sigma_j u_j), sigma_j = sqrt(lambda_j), for t in a
//    list of multiples of the standard deviation (default -2, -1, 1, 2).
//  - Projection of a shape s onto the first J modes: v = Log_m(s) (aligned as above),
//    c_j = g_m(v, u_j), reconstruction r = Exp_m(sum_j c_j u_j); its error is W[s, r]
//    (s undeformed: the energy of deforming the shape into its reconstruction) and the
//    area-weighted RMS vertex distance between s and r after the best rigid alignment of
//    r onto s; both are invariant under rigid motions of s and r.
//
// Cost: n geodesic solves (Interpolate with K steps; run concurrently on
// PgaOptions::num_workers workers, each reusing one Newton structure, i.e. pattern and
// symbolic analyses, across its geodesics), one metric assembly, an n x n eigenproblem,
// and one discrete exponential (K - 1 extrapolation steps) per principal geodesic shape
// or reconstruction.
#ifndef SHELLSPACE_PGA_H_
#define SHELLSPACE_PGA_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "shellspace/extrapolation.h"
#include "shellspace/fixed_vertices.h"
#include "shellspace/interpolation.h"
#include "shellspace/item_source.h"
#include "shellspace/material.h"
#include "shellspace/mean.h"
#include "shellspace/path_energy.h"
#include "shellspace/termination.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// A statistical shape model: what PGA computes and what SaveModel / LoadModel store.
struct PgaModel {
  Faces faces;        // the connectivity of the mean and of every shape it describes
  Positions mean;     // the base point m (m x 3)
  Material material;  // W of the metric, the logarithms and the exponentials
  int num_steps = 4;  // K of every Log_m and Exp_m
  // Fixed vertices (motion kLinear in the logarithms' geodesics and in Exp_m, so a
  // fixed vertex of a reconstruction sits at m + its velocity); empty: none.
  std::vector<bool> fixed;
  std::vector<double> weights;  // the normalized weights a_i of the training shapes
  // Every eigenvalue lambda_1 >= ... >= lambda_n of S (clamped at 0: rounding makes the
  // null ones slightly negative), also those of the modes not kept.
  Eigen::VectorXd variances;
  // u_1 .. u_r (m x 3 each, g_m-orthonormal), r = the rank (see the top).
  std::vector<Positions> modes;

  int num_modes() const { return static_cast<int>(modes.size()); }
  // lambda_j / sum_k lambda_k for every eigenvalue (zeros if they are all zero).
  Eigen::VectorXd ExplainedFractions() const;
};

struct PgaOptions {
  PgaOptions() { extrapolation.max_iterations = 60; }
  int num_steps = 4;            // K of the logarithms and the exponentials (>= 1)
  std::vector<double> weights;  // a_i >= 0, not all zero, normalized; empty: equal
  double rank_tolerance = 1e-10;
  // At most this many modes (0: n); the geodesic mean's pipeline keeps n - 1.
  int max_modes = 0;
  // Fixed vertices: the mask only (the motion is always kLinear, see PgaModel::fixed).
  FixedVertices fixed;
  // The logarithms' geodesic solves (tolerances, Newton settings); their fixed vertices
  // and initial guess are set from `fixed` and `warm_starts`, their threads as below.
  InterpolationOptions interpolation;
  // The exponentials (principal geodesics, reconstructions); fixed as above. Their
  // velocities reach several standard deviations, far longer steps than a geodesic's:
  // where the quasi-Newton stalls, Newton continues from its best iterate and may need
  // more than ExtrapolationOptions' 20 iterations, so 60 here.
  ExtrapolationOptions extrapolation;
  // Optional, one per shape: a path of K + 1 shapes from m to s_i that starts the
  // logarithm's geodesic solve (e.g. the reversed paths of the geodesic mean; an empty
  // path: none for that shape, as the mean has for a zero weight).
  std::vector<Path> warm_starts;
  // Threads in total: the logarithms run on `num_workers` concurrent workers (0:
  // min(num_threads, n)), each solve with num_threads / workers threads. One worker on
  // every thread suits large meshes where concurrent solves compete for memory
  // bandwidth; docs/collections.md.
  int num_threads = DefaultNumThreads();
  int num_workers = 0;
  // Called as each logarithm finishes with (done, n, a one-line detail), from the
  // worker that solved it, one call at a time (nullptr: silent).
  std::function<void(int done, int total, const std::string& detail)> progress;
  // Asked, from the workers, before each logarithm and at each Newton iteration of its
  // geodesic solve, and by GeodesicPga at each iteration of the mean (nullptr: never
  // cancelled); once it returns true, no further solve starts, the running ones stop at
  // their next iteration, and the call throws Cancelled. Thread-safe as
  // DistanceMatrixOptions::cancelled; a logarithm that throws also stops the others
  // from starting.
  std::function<bool()> cancelled;
  // Where the logarithms come from and their results go (item_source.h; item i is
  // Log_m(s_i)); nullptr: all in this process. A source that spreads them over
  // processes (MPI) gives the model to one of them; the others return an empty PgaModel
  // and PgaReport after their share. `progress` reports the logarithms solved here.
  std::shared_ptr<ItemSource> items;
};

// One logarithm: how its geodesic solve went.
struct LogarithmInfo {
  bool converged = false;
  Termination termination = Termination::kConverged;
  std::string message;
  int iterations = 0;         // Newton iterations of the final K-step solve
  int coarse_iterations = 0;  // and of its coarse levels and continuation
  double path_energy = 0.0;   // E_K of the geodesic m -> s_i
  double el_residual = 0.0;
  double norm = 0.0;  // sqrt(g_m(v_i, v_i))
  bool warm_started = false;
  double seconds = 0.0;
};

struct PgaReport {
  bool converged = false;  // every logarithm converged
  std::string message;     // the first failure, or a summary
  std::vector<LogarithmInfo> logarithms;
  Eigen::MatrixXd gram;         // g_m(v_i, v_j), n x n
  std::vector<Positions> logs;  // v_i (m x 3 each)
  int workers = 1;              // concurrent logarithm solves
  double seconds = 0.0;
  double seconds_logarithms = 0.0;
};

// PGA of `shapes` (n >= 2, m x 3 each, the connectivity of `topology`) at the base point
// `base`. Throws shellspace::Error for bad input (fewer than 2 shapes, sizes that
// disagree with the topology, non-finite coordinates, weights of the wrong count,
// negative or all zero, a bad warm start, K < 1); a logarithm that does not converge
// leaves report->converged false (the model is computed from its last iterate).
// Throws Cancelled where options.cancelled asked it to stop.
PgaModel PrincipalGeodesicAnalysis(const Topology& topology, const std::vector<Positions>& shapes,
                                   const Positions& base, const Material& material,
                                   const PgaOptions& options = PgaOptions(), PgaReport* report = nullptr);

// PGA at the geodesic mean (mean.h) of the collection, the whole pipeline: the mean
// with K = pga.num_steps steps per path (mean.weights and mean.fixed are pga's), then
// PGA there with at most n - 1 modes. With warm_start_from_mean, each logarithm's
// geodesic m -> s_i starts from the reversed path s_i -> m of the mean (the same K
// shapes; W's asymmetry makes them differ by little).
struct GeodesicPgaOptions {
  PgaOptions pga;
  MeanOptions mean;  // the mean's Newton settings (its weights and fixed vertices: pga's)
  bool warm_start_from_mean = true;
};
struct GeodesicPgaResult {
  PgaModel model;
  GeodesicMeanResult mean;
  MeanReport mean_report;
  PgaReport report;
  bool converged = false;  // the mean and every logarithm converged
  std::string message;
};
// Errors as GeodesicMean and PrincipalGeodesicAnalysis.
GeodesicPgaResult GeodesicPga(const Topology& topology, const std::vector<Positions>& shapes, const Material& material,
                              const GeodesicPgaOptions& options = GeodesicPgaOptions());

// The aligned discrete logarithm at the model's base point (see the top) with the
// model's K, material and fixed vertices; `interpolation` as PgaOptions::interpolation.
// `path` (optional) receives the geodesic m -> s, its first inner shape aligned.
Positions ModelLogarithm(const Topology& topology, const PgaModel& model, const Positions& shape,
                         const InterpolationOptions& interpolation, InterpolationReport* report = nullptr,
                         Path* path = nullptr);

// Exp_m(sum_j coefficients_j u_j) (coefficients.size() <= num_modes), K steps: the
// shape the coefficients describe. `report` (optional) tells how the shot went.
Positions ModelShape(const Topology& topology, const PgaModel& model, const Eigen::VectorXd& coefficients,
                     const ExtrapolationOptions& extrapolation = PgaOptions().extrapolation,
                     ShootingReport* report = nullptr);

// The principal geodesic of mode j (0-based): Exp_m(t sigma_j u_j) for each t in
// `multiples` (of the standard deviation sigma_j), in that order.
std::vector<Positions> PrincipalGeodesic(const Topology& topology, const PgaModel& model, int mode,
                                         const std::vector<double>& multiples,
                                         const ExtrapolationOptions& extrapolation = PgaOptions().extrapolation,
                                         bool* converged = nullptr);
// The default multiples: -2, -1, 1, 2.
std::vector<double> DefaultSigmaMultiples();

struct Projection {
  Eigen::VectorXd coefficients;  // c_j = g_m(Log_m(s), u_j), j < J
  Positions reconstruction;      // Exp_m(sum_j c_j u_j)
  double error = 0.0;            // W[s, reconstruction]
  double aligned_rms = 0.0;      // RMS vertex distance after alignment (see the top)
  double log_norm = 0.0;         // sqrt(g_m(v, v)) of v = Log_m(s)
  // sqrt(g_m(v, v) - sum_j c_j^2): the part of v the J modes do not describe.
  double residual_norm = 0.0;
  bool converged = false;  // the logarithm and the exponential converged
  std::string message;
  InterpolationReport logarithm;
  ShootingReport exponential;
};

// Projects `shape` onto the first J = num_modes modes (1 <= J <= model.num_modes();
// otherwise a one-line Error) and reconstructs it. Errors as PrincipalGeodesicAnalysis.
Projection Project(const Topology& topology, const PgaModel& model, const Positions& shape, int num_modes,
                   const InterpolationOptions& interpolation = InterpolationOptions(),
                   const ExtrapolationOptions& extrapolation = PgaOptions().extrapolation);

// The rigid-motion-invariant distance of Projection::aligned_rms between shapes a and b:
// sqrt(sum_v w_v |a_v - b'_v|^2 / sum_v w_v), b' = b rigidly aligned onto a (Kabsch,
// weights w_v = a's lumped vertex areas); without the alignment when `align` is false.
double AlignedRmsDistance(const Topology& topology, const Positions& a, const Positions& b, bool align = true);

}  // namespace shellspace

#endif  // SHELLSPACE_PGA_H_
