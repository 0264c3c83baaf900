// shellspace/distances.h
//
// The distance matrix of a collection of shapes s_0 .. s_{n-1} of one connectivity
// (conventions docs/energies.md, method docs/collections.md). For every ordered pair
// (i, j) it solves, the K-step discrete geodesic from s_i to s_j (Interpolate,
// interpolation.h) gives
//     the path energy  E_ij = K sum_k W[s_{k-1}, s_k],
//     the distance     d_ij = sqrt(E_ij),
//     the length       L_ij = sum_k sqrt(W[s_{k-1}, s_k])   (L_ij <= d_ij, equal iff
//                      the path is equidistributed, as a geodesic is to O(1/K)).
// W[s, s~] is not symmetric (the first argument is the undeformed shape), so neither is
// E. By default only i < j is solved, from s_i to s_j, and entry (j, i) is that same
// geodesic's (the matrices are symmetric); with both_directions every j -> i is solved
// too, entry (j, i) is its own, and the asymmetry is reported. The diagonal is zero
// without a solve.
//
// Pairs are independent: num_workers of them are solved at once, each with
// interpolation.num_threads solver threads, and every worker keeps the K-step solve's
// Newton structure (its problem: pattern, order of the unknowns, element partition;
// and the linear solver's symbolic analyses) from one pair to the next. It is reused
// where the next pair has the same unknowns: always when fixed vertices pin the gauge
// in every component (e.g. a fixed boundary), otherwise where the inner shapes' gauge
// vertices (gauge.h, chosen on each pair's starting path) coincide. Every entry is
// the result of Interpolate(s_i, s_j, K, material, interpolation) with exactly these
// options, so it does not depend on num_workers or on the order the pairs run in
// (a solve's last bits do depend on its own thread count, interpolation.num_threads;
// OpenBLAS runs on one thread while the pairs do, so that nothing else changes them).
// Cost: one interpolation per pair, n (n - 1) / 2 of them (n (n - 1) with
// both_directions), shared among the workers.
#ifndef SHELLSPACE_DISTANCES_H_
#define SHELLSPACE_DISTANCES_H_

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "shellspace/interpolation.h"
#include "shellspace/item_source.h"
#include "shellspace/material.h"
#include "shellspace/termination.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// One solved pair: the geodesic from shapes[from] to shapes[to].
struct DistancePair {
  int from = 0, to = 0;
  bool converged = false;
  Termination termination = Termination::kConverged;
  std::string message;        // the solve's own (InterpolationReport::message)
  int iterations = 0;         // Newton iterations of the K-step solve
  int coarse_iterations = 0;  // and of its coarse levels and midpoints
  double el_residual = 0.0;
  double energy = 0.0;        // E
  double distance = 0.0;      // sqrt(E)
  double length = 0.0;        // sum_k sqrt(W_k)
  double seconds = 0.0;       // of this pair's solve (wall clock, on its worker)
};

// Where a distance matrix is: after `done` of `total` pairs, `elapsed` seconds since it
// started; `remaining`, the time left at the rate so far, elapsed (total - done) / done.
struct DistanceProgress {
  int done = 0, total = 0;
  double elapsed = 0.0, remaining = 0.0;
  const DistancePair* pair = nullptr;  // the pair just finished
};

struct DistanceMatrixOptions {
  DistanceMatrixOptions() { interpolation.num_threads = 1; }
  int num_steps = 4;  // K
  // The per-pair solves (solver, tolerances, fixed vertices, ...); num_threads is each
  // pair's solver threads, here by default 1. Its `progress` is not called (concurrent
  // solves would interleave their lines); `progress` below reports the pairs.
  InterpolationOptions interpolation;
  bool both_directions = false;
  // Pairs solved at once. kAutomatic: the hardware threads (DefaultNumThreads) divided
  // by interpolation.num_threads, at least 1 and at most the number of pairs.
  // The defaults, one single-threaded pair per hardware thread, keep every core busy
  // without the synchronization of a solve's own threads, which gain less than a
  // factor 2 on 2 of them. Where the cores are shared with other work, concurrent
  // solves slow each other down (they compete for the caches and the memory system),
  // and fewer workers can be faster; so can more threads per pair where there are fewer
  // pairs than hardware threads.
  static constexpr int kAutomatic = 0;
  int num_workers = kAutomatic;
  // Called after every pair, from the worker that solved it, one call at a time
  // (nullptr: silent).
  std::function<void(const DistanceProgress&)> progress;
  // Asked, from the workers, before each pair and at each Newton iteration of a pair's
  // K-step solve (nullptr: never cancelled); once it returns true, no further pair
  // starts, the running solves stop at their next iteration, and ComputeDistanceMatrix
  // throws Cancelled (nothing half-computed is returned). It must be safe to call from
  // several threads at once (e.g. it reads a std::atomic<bool>). A pair that throws
  // also stops the others from starting; its error is rethrown. Without cancellation
  // the result does not depend on whether the predicate is set.
  std::function<bool()> cancelled;
  // Where the pairs come from and their results go (item_source.h; item i is
  // DistanceMatrix::pairs[i]); nullptr: every pair in this process. A source that
  // spreads the pairs over processes (MPI) gives the matrix to one of them; the others
  // return an empty DistanceMatrix (no pairs) after their share. `progress` reports the
  // pairs this process solves.
  std::shared_ptr<ItemSource> items;
};

struct DistanceMatrix {
  // n x n; row i, column j: from s_i to s_j (see the top for which direction was solved).
  Eigen::MatrixXd energies, distances, lengths;
  // Every pair solved, i < j in row-major order, each followed by (j, i) with
  // both_directions.
  std::vector<DistancePair> pairs;
  bool converged = false;  // every pair converged
  // both_directions: max over i != j of |E_ij - E_ji| / max over all entries of E, and
  // per pair |E_ij - E_ji| / max(E_ij, E_ji) (symmetric, zero diagonal). Without
  // both_directions: 0 and an empty matrix.
  double asymmetry = 0.0;
  Eigen::MatrixXd pair_asymmetry;
  int num_workers = 0;  // the workers used
  double seconds = 0.0;
};

// The distance matrix of `shapes` (n >= 2, each m x 3, finite). Throws shellspace::Error
// for bad input (fewer than 2 shapes, a shape of another size than the topology's,
// non-finite coordinates, K < 1, num_workers < 0, and whatever Interpolate rejects);
// pairs that do not converge keep their last path's numbers, with converged false.
// Throws Cancelled where options.cancelled asked it to stop.
DistanceMatrix ComputeDistanceMatrix(const Topology& topology, const std::vector<Positions>& shapes,
                                     const Material& material,
                                     const DistanceMatrixOptions& options = DistanceMatrixOptions());

}  // namespace shellspace

#endif  // SHELLSPACE_DISTANCES_H_
