// Internal: CHOLMOD's supernodal factorization without its OpenMP threads.
//
// Debian's CHOLMOD 3 opens OpenMP regions of a fixed 4 threads
// (CHOLMOD_OMP_NUM_THREADS, compiled in) to copy and clear supernodes, between the
// dense BLAS calls that do the work. OpenBLAS runs those calls on its own threads, one
// per core; the OpenMP workers, spin-waiting between regions, take the cores from them,
// and each threaded dense call waits for its slowest thread. Serializing CHOLMOD's
// OpenMP leaves the cores to OpenBLAS. Measured on the 2-core machine, one numeric
// factorization of the faces' extrapolation metric (20 k unknowns, 1.1 GFlop): 52 ms
// against 114 ms as shipped (100 ms with OMP_WAIT_POLICY=passive, 180 ms with
// OpenBLAS on one thread). Results are unchanged: the regions only move data.
//
// The guard sets the calling thread's OpenMP max-active-levels to 0 (every parallel
// region then runs on the encountering thread alone) and restores it on exit; other
// threads, and OpenMP code of the caller outside the guard, are not affected.
#ifndef SHELLSPACE_SRC_SERIAL_OPENMP_H_
#define SHELLSPACE_SRC_SERIAL_OPENMP_H_

#include <omp.h>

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

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_SERIAL_OPENMP_H_
