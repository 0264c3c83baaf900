// Internal: the one owner of CHOLMOD's state. Every CHOLMOD call in shellspace goes
// through a CholmodContext (usually the one inside SupernodalCholesky).
//
// A CholmodContext is a cholmod_common started by cholmod_start and finished by
// cholmod_finish, set up for shellspace: nothing printed (failures are returned and
// handled), no error handler. It is not copyable and not thread safe: one context per
// thread of use (CHOLMOD keeps its workspaces in it).
//
// CholmodContext::Serial is the thread guard around CHOLMOD's work: CHOLMOD's OpenMP
// regions serialized (SerialOpenMp) and, if the caller's solver runs on more than one
// thread, OpenBLAS on one thread (SerialBlas); see linalg/serial_threads.h for why.
#ifndef SHELLSPACE_SRC_LINALG_CHOLMOD_CONTEXT_H_
#define SHELLSPACE_SRC_LINALG_CHOLMOD_CONTEXT_H_

#include <cholmod.h>

#include "linalg/serial_threads.h"

namespace shellspace {
namespace internal {

class CholmodContext {
 public:
  CholmodContext();
  ~CholmodContext();
  CholmodContext(const CholmodContext&) = delete;
  CholmodContext& operator=(const CholmodContext&) = delete;

  cholmod_common* get() { return &common_; }
  const cholmod_common* get() const { return &common_; }
  cholmod_common* operator->() { return &common_; }
  const cholmod_common* operator->() const { return &common_; }

  // The guards for the lifetime of one CHOLMOD call (or a few): construct on the stack.
  class Serial {
   public:
    explicit Serial(int solver_threads) : blas_(solver_threads) {}

   private:
    SerialOpenMp openmp_;
    SerialBlas blas_;
  };

 private:
  cholmod_common common_;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_LINALG_CHOLMOD_CONTEXT_H_
