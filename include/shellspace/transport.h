// shellspace/transport.h
//
// Discrete parallel transport by Schild's ladder, deformation transfer, holonomy and
// geodesic triangles with their barycenter (paper sections 4 and 5; conventions
// docs/energies.md; how the ladder is solved: docs/solvers.md).
//
// Geodesic parallelogram (paper Fig. 5). Given s_A, s_B, s_C, s_D is built in four
// steps, each geodesic a discrete geodesic with K steps (K even, the paper's K = 4):
//   (i)   the K-step geodesic s_C -> s_B (Interpolate),
//   (ii)  its midpoint s_x (shape K/2),
//   (iii) the K/2-step geodesic s_A -> s_x,
//   (iv)  K/2 extrapolation steps from its last two shapes (ExtrapolateStep), so that
//         s_A .. s_x .. s_D is a K-step discrete geodesic with midpoint s_x.
// Odd K has no midpoint shape and is rejected (an Error): the two diagonals of the
// parallelogram must share a node. In flat space s_D = s_B + s_C - s_A.
// With fixed vertices (FixedVertices, motion kLinear) the geodesics move them linearly
// and the extrapolation continues that motion (FixedMotion::kLinear), so a fixed
// vertex of s_D sits at s_B + s_C - s_A. Without fixed vertices s_D is defined only up
// to a rigid motion; it is returned rigidly aligned (Kabsch, uniform weights) onto
// s_B + s_C - s_A, which keeps the ladder free of rigid drift.
//
// Transport along a path s_0 = s_A, ..., s_N (N rungs): with s'_0 = s_C, rung n is the
// parallelogram (s_n, s_{n+1}, s'_n) -> s'_{n+1}. The pair (s_N, s'_N) carries the
// variation. The variation is scaled down first, s'_0 = s_A + eps (s_C - s_A), and the
// result scaled back, s_N + (s'_N - s_N) / eps (linear in the displacement; the paper
// uses eps = 1e-2); eps = 1 transports the variation as it is. A finite variation is
// transported with an error that shrinks with eps (the ladder is exact to first order
// in the variation), while the solves of very short geodesics lose accuracy to
// rounding; by default eps is chosen from an estimate of that error:
//   the first rung is solved at a trial eps and at eps / 2; the difference of their
//   scaled-back results, e(eps) ~ 2 |r(eps) - r(eps / 2)| / |v| (Frobenius norms, v =
//   s_C - s_A, r(eps / 2) rigidly aligned onto r(eps) where no vertex is fixed; the
//   factor 2 assumes the error linear in eps, which bounds the quadratic behaviour
//   seen on smooth problems), times N (the rungs' errors add up at worst) is the
//   estimate. Trials start at eps = 1 and shrink (to a 1-2-5 value,
//   at least to eps / 2) until the estimate is at most epsilon_tolerance, down to
//   1e-2, the paper's value, below which short geodesics stall at rounding level;
//   the chosen trial's rung is the ladder's first. Cost: one extra rung where eps = 1
//   passes, two per further trial.
//
// The parallelogram's geodesics start from the linear blend without coarse to fine
// (they are short, and the blend is close, so coarse to fine costs more than it saves).
// Warm starts: every geodesic of rung n >= 1 starts Newton's method from the same
// geodesic of rung n - 1, shifted by the linear blend of the change of its end shapes
// (the ladder moves smoothly), which typically saves the coarse-to-fine and
// continuation stages of Interpolate. (With InterpolationSolver::kNewton only; the Ceres
// solver runs Interpolate from scratch. Newton's line search on E cannot resolve the
// tiny energies of very short geodesics on small meshes, where it stalls above the
// tolerance; the Ceres solver, on the exact least-squares form, does not.)
// A transport keeps what its rungs' solves share: the K-step and K/2-step geodesics'
// Newton problems (pattern, unknowns' order) with their block factorizations'
// orderings and symbolic analyses, and the extrapolation's structure and ordering
// (results unchanged; the kept structures cost some memory).
// Cost: per rung one K-step and one K/2-step geodesic (interpolation.h) and K/2
// extrapolation steps (extrapolation.h).
//
// Distances: the geodesic distance d(a, b) is approximated by the discrete length
// L = sum_k sqrt(W[s_{k-1}, s_k]) of the K-step discrete geodesic; d^2 ~ E = K sum_k W
// (E >= L^2 with equality when equidistributed). Units: length * sqrt(mu).
#ifndef SHELLSPACE_TRANSPORT_H_
#define SHELLSPACE_TRANSPORT_H_

#include <array>
#include <functional>
#include <limits>
#include <optional>
#include <string>
#include <vector>

#include "shellspace/extrapolation.h"
#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/path_energy.h"
#include "shellspace/termination.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

struct TransportOptions {
  // K: steps of each parallelogram diagonal (even, >= 2; the paper uses 4).
  int num_steps = 4;
  // eps in (0, 1]: the variation's scale while it is transported; unset: chosen from
  // the estimate of the ladder's error (see the top).
  std::optional<double> epsilon;
  // The smallest eps the automatic choice tries (the paper's value; below it the
  // parallelograms' short geodesics stall at rounding level).
  static constexpr double kMinimumAutomaticEpsilon = 1e-2;
  // The automatic eps: the estimated relative error of the transported variation it
  // aims at (> 0).
  double epsilon_tolerance = 1e-3;
  // The fixed vertices (motion kLinear: linearly in every geodesic, see the top).
  // They override interpolation.fixed and extrapolation.fixed.
  FixedVertices fixed;
  // Start the geodesics of rung n >= 1 from rung n - 1's (see the top).
  bool warm_start = true;
  // Solver settings of the geodesics and the extrapolation steps (their `fixed`,
  // and `progress` are set by the transport). The geodesics' absolute
  // tolerance defaults to 1e-10 (not Interpolate's 1e-12): the short geodesics of a
  // ladder have tiny Euler-Lagrange residuals at the linear blend, so the relative
  // tolerance falls below the residual's rounding level, which only Newton detects.
  // Transport raises the absolute tolerance further to relative_tolerance times the
  // EL residual of the K-step linear blend path[0] -> path[N] (the scale of the whole
  // transport, which does not shrink with eps or the rung length): every rung is then
  // solved to the accuracy of a geodesic along the whole path, not below the residual's
  // rounding level, where Newton stalls. At most 50 iterations per solve (warm-started
  // solves need far fewer). The extrapolation steps' absolute tolerance is
  // raised to that tolerance over K: they continue the half geodesic to a K-step path
  // whose Euler-Lagrange residual at s_k is K |F|_inf, so each shape of the ladder
  // satisfies its Euler-Lagrange equation to the same tolerance.
  InterpolationOptions interpolation = [] {
    InterpolationOptions defaults;
    defaults.absolute_tolerance = 1e-10;
    defaults.max_iterations = 50;
    return defaults;
  }();
  ExtrapolationOptions extrapolation;
  // One line per rung (nullptr: silent).
  std::function<void(const std::string&)> progress;
};

struct ParallelogramReport {
  bool converged = false;
  Termination termination = Termination::kConverged;  // the first failed solve's, or kConverged
  std::string message;
  InterpolationReport diagonal;                    // s_C -> s_B, K steps
  InterpolationReport half;                        // s_A -> s_x, K/2 steps
  std::vector<ExtrapolationReport> extrapolation;  // K/2 steps from s_x
  double seconds = 0.0;
};

// The geodesics a parallelogram computed: diagonal s_C .. s_B (K + 1 shapes) and the
// other diagonal s_A .. s_x .. s_D (K + 1 shapes, s_D last).
struct ParallelogramPaths {
  Path diagonal;
  Path other;
};

// s_D of the geodesic parallelogram (s_A, s_B, s_C) (see the top). `guess` (optional,
// from an earlier parallelogram): initial paths for the two geodesics (K + 1 and
// K/2 + 1 shapes; empty entries are computed by Interpolate). Throws shellspace::Error
// for bad input (sizes, odd K, masks); non-convergence is reported, not thrown.
Positions GeodesicParallelogram(const Topology& topology, const Positions& a, const Positions& b,
                                const Positions& c, const Material& material,
                                const TransportOptions& options = TransportOptions(),
                                ParallelogramReport* report = nullptr, ParallelogramPaths* paths = nullptr,
                                const ParallelogramPaths* guess = nullptr);

struct TransportResult {
  bool converged = false;     // every rung converged
  Termination termination = Termination::kConverged;  // the first failed rung's, or kConverged
  std::string message;
  Positions shape;            // s_N + (s'_N - s_N) / eps: the shape at s_N carrying the variation
  Positions variation;        // shape - s_N (displacement, m x 3)
  Path ladder;                // s'_0 .. s'_N as transported (scaled by eps)
  double epsilon = 1.0;       // the eps used (given, or chosen)
  // The estimate of the relative error of `variation` that eps causes (see the top);
  // NaN where eps was given.
  double epsilon_error = std::numeric_limits<double>::quiet_NaN();
  int epsilon_trials = 0;     // rungs solved to choose eps beyond the ladder's own
  std::vector<ParallelogramReport> rungs;
  double seconds = 0.0;
};

// Transports the variation (path[0], variation_shape) along `path` (N + 1 >= 1 shapes;
// N = 0 returns the variation itself). Errors as GeodesicParallelogram, and eps must
// be in (0, 1].
TransportResult Transport(const Topology& topology, const Path& path, const Positions& variation_shape,
                          const Material& material, const TransportOptions& options = TransportOptions());

// The K-step discrete geodesic a -> b (Interpolate with options.interpolation and
// options.fixed), as the transport computes its base paths.
Path Geodesic(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
              const Material& material, const TransportOptions& options, InterpolationReport* report = nullptr);

// Combining two variations s' = first, s'' = second of s into s''' (paper Fig. 6):
//  kParallelogram (A): one parallelogram (s, s', s''), i.e. transport along s -> s';
//  kSecondAlongFirst (B): transport (s, s'') along the N-step geodesic s -> s';
//  kFirstAlongSecond (C): transport (s, s') along the N-step geodesic s -> s''.
enum class CombineMethod { kParallelogram, kSecondAlongFirst, kFirstAlongSecond };
struct CombineResult {
  TransportResult transport;
  Path base;  // the path transported along (s, s' for (A); the geodesic for (B), (C))
};
CombineResult Combine(const Topology& topology, const Positions& s, const Positions& first,
                      const Positions& second, CombineMethod method, int num_rungs, const Material& material,
                      const TransportOptions& options = TransportOptions());

// Holonomy: the variation (vertices[0], variation_shape) transported around the closed
// geodesic triangle vertices[0] -> [1] -> [2] -> [0], each edge an `num_edge_steps`-step
// discrete geodesic (so 3 num_edge_steps rungs). The distance is the L2(s_0) norm
// sqrt(sum_v a_v |x_v - y_v|^2) (a_v: lumped vertex areas of vertices[0], eigenmodes.h)
// between the returned and the initial variation shape, after the best rigid alignment
// with those weights when no vertex is fixed (a variation is defined modulo rigid
// motions).
struct HolonomyResult {
  Path loop;                   // the closed path, 3 num_edge_steps + 1 shapes
  TransportResult transport;   // transport.shape: the returned variation shape
  Positions returned;          // transport.shape, aligned as described (the compared shape)
  double distance = 0.0;       // L2 distance between `returned` and the initial variation shape
  double variation_norm = 0.0; // L2 norm of variation_shape - vertices[0]
};
HolonomyResult Holonomy(const Topology& topology, const std::array<Positions, 3>& vertices,
                        const Positions& variation_shape, int num_edge_steps, const Material& material,
                        const TransportOptions& options = TransportOptions());

// Geodesic triangle and barycenter (paper Fig. 10). The barycenter M minimizes
// sum_i E[M -> vertex_i] over M and the inner shapes of the three K-step paths (one
// joint problem, ~ sum of squared distances), solved by ceres::Solve (Levenberg-
// Marquardt, sparse normal Cholesky) from M = the mean of the vertices with the paths
// from Interpolate; the rigid gauge of M and every inner shape is removed (gauge.h).
// Fixed vertices of M sit at the vertices' mean.
// For every inner node P_t of each edge geodesic (t = k / num_edge_steps) it reports the
// distance d(M, P_t) and the flat comparison value of Stewart's theorem,
//     flat^2 = (1 - t) d(M, P_0)^2 + t d(M, P_1)^2 - t (1 - t) L_edge^2,
// the distance in a flat triangle with the same side lengths and vertex distances;
// d(M, P_t) > flat indicates positive sectional curvature (paper section 5).
struct TriangleEdgePoint {
  int edge = 0;          // 0: v0 -> v1, 1: v1 -> v2, 2: v2 -> v0
  double t = 0.0;
  double distance = 0.0; // d(M, P_t), discrete length of the K-step geodesic
  double flat = 0.0;     // Stewart's flat comparison value
};
struct TriangleResult {
  std::array<Path, 3> edges;            // edge geodesics, num_edge_steps steps each
  std::array<double, 3> edge_lengths{};  // their discrete lengths
  Positions barycenter;
  std::array<Path, 3> spokes;           // M -> vertex_i, K steps each
  std::array<double, 3> vertex_distances{};
  double objective = 0.0;               // sum_i E[M -> vertex_i]
  std::vector<TriangleEdgePoint> points;
  bool converged = false;
  Termination termination = Termination::kConverged;  // the barycenter's solve
  std::string message;
  double seconds = 0.0;
};
TriangleResult GeodesicTriangle(const Topology& topology, const std::array<Positions, 3>& vertices, int num_edge_steps,
                                int num_spoke_steps, const Material& material,
                                const TransportOptions& options = TransportOptions());

// The rigid motion of `moving` that best matches `target` in the weighted least-squares
// sense (Kabsch; weights one per vertex, empty: uniform), applied to `moving`.
Positions RigidlyAligned(const Positions& moving, const Positions& target, const Eigen::VectorXd& weights = {});

}  // namespace shellspace

#endif  // SHELLSPACE_TRANSPORT_H_
