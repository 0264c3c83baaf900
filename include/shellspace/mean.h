// shellspace/mean.h
//
// Means of a collection of shapes s_1 .. s_n of one connectivity, with weights
// a_i >= 0 (normalized to sum 1; conventions docs/energies.md, method
// docs/collections.md). W[s, s~] is not symmetric: both means deform the inputs into
// the mean, i.e. the inputs are the undeformed (first) arguments.
//
//  - ElasticAverage: s* = argmin_s sum_i a_i W[s_i, s], the shape that the inputs
//    deform into most cheaply (paper section 6, "elastic average").
//  - GeodesicMean: the discrete Frechet mean, argmin_s sum_i a_i E_K[s_i, ..., s],
//    jointly over the mean and the K - 1 inner shapes of each of the n discrete paths
//    from s_i to it (n (K - 1) + 1 free shapes), started from the elastic average.
//
// Both run shellspace's exact Newton method (interpolation.h) on the free coordinates
// of their shapes, the rigid-motion gauge of every free shape removed (gauge.h). The
// geodesic mean's Hessian couples each path's shapes to their neighbours and the last
// inner shape of every path to the mean, nothing else: it is solved by conjugate
// gradients preconditioned by one Cholesky factorization per free shape (the mean's
// block holds the sum of all n paths' contributions), never by one joint
// factorization. Cost per Newton iteration: n (elastic average) or n K (geodesic
// mean) passes over the elements, one (resp. n (K - 1) + 1) sparse block
// factorizations when they are refreshed, and a few CG iterations.
//
// The geodesic mean starts from the elastic average with loosely solved geodesics
// s_i -> average as paths, coarse to fine in K (MeanOptions::coarse_to_fine).
// Convergence is judged, as for interpolation, by the max-norm of the objective's
// gradient over the coordinates of the non-fixed vertices of every free shape (the
// hand-derived reference), relative to its value at the start (elastic average) or with
// linear paths from the inputs to the starting mean (geodesic mean), with an absolute
// floor and the rounding floor of Newton (interpolation.h).
#ifndef SHELLSPACE_MEAN_H_
#define SHELLSPACE_MEAN_H_

#include <functional>
#include <string>
#include <vector>

#include "shellspace/fixed_vertices.h"
#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/path_energy.h"
#include "shellspace/process_group.h"
#include "shellspace/termination.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

struct MeanOptions {
  // a_i >= 0, one per shape, not all zero; normalized to sum 1. Empty: equal weights.
  std::vector<double> weights;
  // The starting mean (m x 3). Empty: the elastic average starts from the candidate
  // with the least objective among the inputs and their weighted Euclidean average
  // sum_i a_i s_i (each input first rigidly aligned to the best input where no vertex
  // is fixed; left out where a triangle degenerates); the geodesic mean from the
  // elastic average.
  Positions initial_mean;
  // Fixed vertices (motion kLinear): in the mean at the weighted average sum_i a_i s_i
  // of their input positions; in path i's inner shape k at their blend
  // (1 - k/K) s_i + k/K mean. At least one vertex must be free.
  FixedVertices fixed;
  // Newton as in InterpolationOptions (the geodesic mean always uses kBlockPcg).
  HessianSource hessian = HessianSource::kHandDerived;
  NewtonLinearSolver linear_solver = NewtonLinearSolver::kBlockPcg;
  FillOrdering ordering = FillOrdering::kAutomatic;
  bool reduce_model = true;
  // GeodesicMean, even K >= 4: first the K/2-step geodesic mean (recursively), each of
  // its paths refined by geodesic midpoints, then the K-step joint solve (as
  // interpolation's coarse to fine).
  bool coarse_to_fine = true;
  double relative_tolerance = 1e-10;
  double absolute_tolerance = 1e-12;
  // As InterpolationOptions' (the final joint solve only).
  bool continue_to_rounding_floor = false;
  int max_iterations = 300;
  int num_threads = DefaultNumThreads();
  // The processes that share the computation (process_group.h; default: this one).
  // Every process calls with the same arguments and gets the same result, bit for bit
  // that of one process with the same num_threads: the elastic average's inputs, the
  // geodesic mean's paths (their initial geodesics, midpoints and their share of each
  // joint Newton iteration: element evaluation, block factorizations and
  // preconditioner solves) are dealt round-robin; the sums over them (the mean's
  // gradient and Hessian block, the energy) are formed in input order on every
  // process, and the rest of the iteration (CG's products, the line search) runs on
  // each. Exchanged per Newton iteration: every path's gradient and Hessian values;
  // per CG iteration: the preconditioned residual. (Inside both means BLAS runs on one
  // thread, since OpenBLAS's rounding follows the cores a process may use.)
  ProcessGroup processes;
  // Called once per Newton iteration with a one-line message (nullptr: silent).
  std::function<void(const std::string&)> progress;
};

struct MeanReport {
  bool converged = false;
  Termination termination = Termination::kMaxIterations;  // why the Newton solve stopped
  std::string message;
  int iterations = 0;                // Newton iterations of the final solve
  int elastic_average_iterations = 0;  // GeodesicMean: those of its starting elastic average
  // GeodesicMean: Newton iterations of its initial paths, coarse levels and midpoints.
  int coarse_iterations = 0;
  double objective = 0.0;            // sum_i a_i W[s_i, mean], or sum_i a_i E_K of path i
  double initial_el_residual = 0.0;  // the gradient's max-norm at the start
  double el_residual = 0.0;          // and at the result (free coordinates)
  double tolerance = 0.0;            // the tolerance applied
  // ElasticAverage: the input it started from (-1: the given start or the average).
  int start_index = -1;
  std::vector<double> weights;       // the normalized weights used
  // Per input: W[s_i, mean] (elastic average) or E_K[s_i, ..., mean] (geodesic mean).
  std::vector<double> energies;
  double seconds = 0.0;
};

// The elastic average of `shapes` (n >= 1, each m x 3). Throws shellspace::Error for bad
// input (no shapes, sizes that disagree with the topology, non-finite coordinates,
// weights of the wrong count, negative or all zero); a solve that does not converge
// returns its last iterate with report->converged false.
Positions ElasticAverage(const Topology& topology, const std::vector<Positions>& shapes, const Material& material,
                         const MeanOptions& options = MeanOptions(), MeanReport* report = nullptr);

struct GeodesicMeanResult {
  Positions mean;
  // paths[i]: s_i = paths[i][0], ..., paths[i][K] = mean (K + 1 shapes).
  std::vector<Path> paths;
};

// The geodesic mean with K = num_steps >= 1 steps per path (K = 1: the elastic
// average, no inner shapes). Errors and convergence as ElasticAverage.
GeodesicMeanResult GeodesicMean(const Topology& topology, const std::vector<Positions>& shapes, int num_steps,
                                const Material& material, const MeanOptions& options = MeanOptions(),
                                MeanReport* report = nullptr);

}  // namespace shellspace

#endif  // SHELLSPACE_MEAN_H_
