#include "linalg/serial_threads.h"

#include <dlfcn.h>

#include <mutex>

namespace shellspace {
namespace internal {
namespace {

using GetThreads = int (*)();
using SetThreads = void (*)(int);

struct OpenBlas {
  GetThreads get = nullptr;
  SetThreads set = nullptr;
  std::mutex mutex;
  int guards = 0;  // SerialBlas guards alive, on any thread
  int saved = 1;   // the thread count before the first of them
};

// OpenBLAS's thread control, looked up in the process (absent with another BLAS).
OpenBlas& TheOpenBlas() {
  static OpenBlas* blas = [] {
    auto* b = new OpenBlas;
    b->get = reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
    b->set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
    if (b->get == nullptr) b->set = nullptr;
    return b;
  }();
  return *blas;
}

}  // namespace

SerialBlas::SerialBlas(int solver_threads) : active_(solver_threads > 1 && TheOpenBlas().set != nullptr) {
  if (!active_) return;
  OpenBlas& blas = TheOpenBlas();
  std::lock_guard<std::mutex> lock(blas.mutex);
  if (blas.guards++ == 0) {
    blas.saved = blas.get();
    if (blas.saved != 1) blas.set(1);
  }
}

SerialBlas::~SerialBlas() {
  if (!active_) return;
  OpenBlas& blas = TheOpenBlas();
  std::lock_guard<std::mutex> lock(blas.mutex);
  if (--blas.guards == 0 && blas.saved != 1) blas.set(blas.saved);
}

void SolveCeres(const ceres::Solver::Options& options, ceres::Problem* problem, ceres::Solver::Summary* summary) {
  SerialOpenMp serial_openmp;
  SerialBlas serial_blas(options.num_threads);
  ceres::Solve(options, problem, summary);
}

}  // namespace internal
}  // namespace shellspace
