// Internal: shellspace's solvers parallelize with their own threads (num_threads);
// the libraries under them are kept from adding theirs.
//
// SerialOpenMp, around CHOLMOD's factorizations. Debian's CHOLMOD 3 opens OpenMP
// regions of a fixed 4 threads (CHOLMOD_OMP_NUM_THREADS, compiled in) to copy and
// clear supernodes between the dense BLAS calls that do the work. The OpenMP workers,
// spin-waiting between regions, take the cores from the BLAS threads, and each
// threaded dense call waits for its slowest thread: a factorization then takes about
// twice as long. The regions only move data: results are unchanged. The guard sets
// the calling thread's OpenMP max-active-levels to 0 (every parallel region then runs
// on the encountering thread alone) and restores it; other threads, and the caller's
// OpenMP code outside the guard, are not affected.
//
// SerialBlas, around a solver that runs on several threads of its own. OpenBLAS
// (Debian's default BLAS) runs each large dense call on all cores, and its idle
// workers spin; next to the solver's threads (parallel element evaluation, the block
// preconditioner's concurrent triangular solves) they oversubscribe the cores.
// OpenBLAS's thread count is process-wide: the first guard in sets it to 1 and the
// last one out restores it (guards on several threads share that). A BLAS other than
// OpenBLAS (no openblas_set_num_threads in the process) is left as it is. Results are
// unchanged up to the rounding of the dense kernels.
//
// CHOLMOD is called through linalg/cholmod_context.h's CholmodContext::Serial, which
// applies both.
#ifndef SHELLSPACE_SRC_SERIAL_THREADS_H_
#define SHELLSPACE_SRC_SERIAL_THREADS_H_

#include <omp.h>

#include <ceres/ceres.h>

namespace shellspace {
namespace internal {

class SerialOpenMp {
 public:
  SerialOpenMp() : saved_(omp_get_max_active_levels()) { omp_set_max_active_levels(0); }
  ~SerialOpenMp() { omp_set_max_active_levels(saved_); }
  SerialOpenMp(const SerialOpenMp&) = delete;
  SerialOpenMp& operator=(const SerialOpenMp&) = delete;

 private:
  int saved_;
};

// Active only if `solver_threads` > 1 (a single-threaded solver leaves the cores to BLAS).
// With Always, active whatever the threads: the collections' items (distances.h, pga.h)
// then have last bits that depend on their own thread count only, not on how many run
// beside them, in this process or in others (item_source.h).
class SerialBlas {
 public:
  struct Always {};
  explicit SerialBlas(int solver_threads);
  explicit SerialBlas(Always) : SerialBlas(2) {}
  ~SerialBlas();
  SerialBlas(const SerialBlas&) = delete;
  SerialBlas& operator=(const SerialBlas&) = delete;

 private:
  bool active_;
};

// ceres::Solve with both guards: CHOLMOD's OpenMP serialized, OpenBLAS on one thread if
// Ceres runs on several (options.num_threads).
void SolveCeres(const ceres::Solver::Options& options, ceres::Problem* problem, ceres::Solver::Summary* summary);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SERIAL_THREADS_H_
