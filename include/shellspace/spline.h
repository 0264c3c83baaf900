// shellspace/spline.h
//
// Discrete Riemannian splines (key-frame animation): the path s_0, ..., s_K through
// given key frames that minimizes the time-discrete integrated squared covariant
// acceleration (Heeren, Rumpf, Schroeder, Wardetzky, Wirth, "Splines in the space of
// shells", SGP 2016; conventions docs/energies.md; when to use it: docs/splines.md):
//     F[s_0, ..., s_K] = 4 K^3 sum_k W[s_k, s~_k],
// where the dual shape s~_k is the geodesic midpoint of s_k's neighbours, the inner
// shape of the 2-step discrete geodesic (s_{k-1}, s~_k, s_{k+1}). The key frames are
// fixed shapes at given indices; the others are free. An open spline sums over
// k = 1 .. K - 1 and has key frames at 0 and K; a periodic one has the K shapes
// s_0 .. s_{K-1}, wraps the indices (s_K = s_0) and sums over every k.
// Per step, 4 K^4 W[s_k, s~_k] approximates the squared acceleration |D_t s'|^2 at k
// (so F is its Riemann sum) and K^2 W[s_{k-1}, s_k] the dissipation rate g(s', s').
//
// Method. Each s~_k solves dE_k/ds~ = 0, E_k = W[s_{k-1}, s~] + W[s~, s_{k+1}]; all
// midpoints are solved together (their Hessian is block diagonal, one block per k),
// warm-started from their linear prediction along the step, by chord steps on the
// factors of the last iterate's blocks while those contract the residual, else by the
// exact Newton method of interpolation.h. The ones at key frames, where the piecewise
// geodesic kinks, start as 2-step geodesics of their neighbours. The reduced gradient
// of F over the free shapes is exact by the adjoint method: with H_k the Hessian of E_k
// in s~ (rigid-motion gauge removed, gauge.h),
//     dF/ds_j = dF/ds_j|_{s~ fixed} - sum_{k = j +- 1} (d^2 E_k / ds~ ds_j)^T H_k^{-1} dF/ds~_k,
// one solve with H_k's factors per k and one product with the hand-derived mixed
// Hessian. F is minimized by a Gauss-Newton method on the reduced problem: with
// r_k = s~_k - s_k and W ~ 1/2 r^T G r, the step solves P^T A P d = -dF/ds, A the
// Gauss-Newton matrix J^T J of F's terms in (s~, s) (the functors' residuals, exact
// at r = 0) and P = [ds~/ds; I], ds~/ds = -H~^{-1} (d^2 E / ds~ ds). A product with
// P^T A P costs two solves with the H_k's factors (already there for the gradient) and
// three sparse products. CG solves it to a relative residual of
// min(0.1, sqrt(|g| / |g_0|)) (g the reduced gradient, g_0 at the piecewise geodesic),
// preconditioned by the quadratic model of F near a smooth path, K^3 (D^T D) (x) G: D
// the second difference in time over the free shapes, G the Hessian of W at rest at
// one shape (twice the metric), factorized once; applying it costs one solve with G
// per free shape. A backtracking (Armijo) line search on F keeps every step a descent
// that respects the membrane barrier; its trials warm-start the dual shapes from their
// linear prediction along the step. The midpoints are solved loosely while the reduced
// gradient is large and tightly near the end (their tolerance falls with its square).
// Initialization: the piecewise discrete geodesic through the key frames (Interpolate,
// each segment with its number of steps).
//
// Convergence: the max-norm of the reduced gradient of F over the coordinates of the
// non-fixed vertices of the free shapes is at most
//     max(relative_tolerance * (its value at the piecewise geodesic), absolute_tolerance).
// Cost per iteration (line search trials aside): one evaluation of the midpoints'
// elements with Hessians (coupled to their neighbours) and one factorization of each of
// the K - 1 (periodic: K) blocks, one evaluation of F's elements with the Gauss-Newton
// matrix, per CG iteration two back-substitutions with the blocks and one solve with G
// per free shape, and a few gradient evaluations and back-substitutions for the
// midpoints' chord steps. Gauss-Newton neglects only terms that vanish with the r_k
// (the residuals' curvature and the adjoint's, proportional to dF/ds~), so it converges
// linearly, fast where the accelerations are small (iterations measured:
// docs/splines.md).
#ifndef SHELLSPACE_SPLINE_H_
#define SHELLSPACE_SPLINE_H_

#include <functional>
#include <string>
#include <vector>

#include "shellspace/fixed_vertices.h"
#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/termination.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// The key frames of a spline: shapes[i] at index indices[i] (strictly increasing).
// Open: indices[0] = 0 and indices.back() = K, at least 3 key frames. Periodic: indices
// in [0, K), at least 2 key frames.
struct SplineKeyFrames {
  std::vector<Positions> shapes;
  std::vector<int> indices;
};

// Key frames at 0, M, 2M, ...: for an open spline of n key frames K = (n - 1) M, for a
// periodic one K = n M (its last segment returns to the first key frame).
SplineKeyFrames EvenlySpacedKeyFrames(std::vector<Positions> shapes, int steps_per_segment);

struct SplineOptions {
  bool periodic = false;
  // Fixed vertices (motion kLinear): in the free shapes of a segment between two key
  // frames at their linear blend; in a dual shape at the average of its neighbours'.
  // At least one vertex must be free.
  FixedVertices fixed;
  HessianSource hessian = HessianSource::kHandDerived;
  FillOrdering ordering = FillOrdering::kAutomatic;
  bool reduce_model = true;
  // The initializing geodesics (Interpolate's relative tolerance; the rest as
  // InterpolationOptions' defaults with this struct's fixed vertices and threads).
  double geodesic_relative_tolerance = 1e-8;
  // Of the reduced gradient (see the top).
  double relative_tolerance = 1e-4;
  double absolute_tolerance = 1e-10;
  int max_iterations = 300;
  int num_threads = DefaultNumThreads();
  // Called once per iteration with a one-line progress message (nullptr: silent).
  std::function<void(const std::string&)> progress;
};

struct SplineReport {
  bool converged = false;
  Termination termination = Termination::kMaxIterations;
  std::string message;
  int iterations = 0;            // Gauss-Newton iterations
  int cg_iterations = 0;         // CG iterations of their directions, in total
  int evaluations = 0;           // evaluations of F (midpoint solves), line search included
  int midpoint_iterations = 0;   // Newton iterations of the midpoint solves, in total
  int geodesic_iterations = 0;   // Newton iterations of the initializing geodesics
  double initial_residual = 0.0;  // reduced gradient's max-norm at the piecewise geodesic
  double residual = 0.0;          // and at the result
  double tolerance = 0.0;         // the tolerance applied
  double spline_energy = 0.0;     // F at the result
  double piecewise_spline_energy = 0.0;  // F at the piecewise geodesic
  // Per step k = 1 .. K: K^2 W[s_{k-1}, s_k] (periodic: step K returns to s_0).
  std::vector<double> dissipation;
  // Per shape k = 0 .. K (open; 0 at the ends) or 0 .. K - 1 (periodic):
  // 4 K^4 W[s_k, s~_k].
  std::vector<double> acceleration;
  double seconds = 0.0;
  double seconds_initialization = 0.0;  // the piecewise geodesic
  // Of the iterations: the directions (CG), the line searches (the midpoint solves) and
  // the reduced gradients with the Hessians and factorizations they need.
  double seconds_direction = 0.0;
  double seconds_line_search = 0.0;
  double seconds_gradient = 0.0;
};

// The spline through `key_frames` with K = num_steps steps: K + 1 shapes (open) or K
// (periodic), the key frames copied bit for bit. Throws shellspace::Error for bad input
// (too few key frames, indices out of order or range, sizes that disagree with the
// topology, non-finite coordinates); a solve that does not converge returns its last
// iterate with report->converged false.
Path Spline(const Topology& topology, const SplineKeyFrames& key_frames, int num_steps, const Material& material,
            const SplineOptions& options = SplineOptions(), SplineReport* report = nullptr);

// F at a path (K + 1 shapes open, K periodic) with every dual shape solved to an
// Euler-Lagrange residual of `midpoint_tolerance` (max-norm, absolute), and, if
// `gradient` is not null, its reduced gradient (one m x 3 matrix per shape, zero at the
// shapes in `constant` (the key frames) and at fixed vertices). `acceleration`
// (optional) receives the per-shape values as SplineReport's. Uses options.periodic,
// fixed, hessian, reduce_model, num_threads.
double SplineEnergy(const Topology& topology, const Path& path, const std::vector<int>& constant,
                    const Material& material, const SplineOptions& options, double midpoint_tolerance,
                    std::vector<Positions>* gradient = nullptr, std::vector<double>* acceleration = nullptr);

}  // namespace shellspace

#endif  // SHELLSPACE_SPLINE_H_
