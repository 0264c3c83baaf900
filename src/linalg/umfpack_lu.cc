#include "linalg/umfpack_lu.h"

#include <string>

#include "linalg/memory_budget.h"

namespace shellspace {
namespace internal {

UmfpackLu::UmfpackLu(int refinement_steps) {
  umfpack_di_defaults(control_);
  control_[UMFPACK_ORDERING] = UMFPACK_ORDERING_METIS;
  control_[UMFPACK_IRSTEP] = refinement_steps;
}

UmfpackLu::~UmfpackLu() {
  if (numeric_) umfpack_di_free_numeric(&numeric_);
  if (symbolic_) umfpack_di_free_symbolic(&symbolic_);
}

bool UmfpackLu::Factorize(int n, const int* ap, const int* ai, const double* ax) {
  ap_ = ap, ai_ = ai, ax_ = ax;
  if (!symbolic_ && umfpack_di_symbolic(n, n, ap, ai, ax, &symbolic_, control_, info_) != UMFPACK_OK) {
    // UMFPACK built without METIS: AMD.
    control_[UMFPACK_ORDERING] = UMFPACK_ORDERING_AMD;
    if (symbolic_) umfpack_di_free_symbolic(&symbolic_);
    if (umfpack_di_symbolic(n, n, ap, ai, ax, &symbolic_, control_, info_) != UMFPACK_OK) return false;
  }
  if (numeric_ == nullptr) {
    // UMFPACK's estimate of the numeric factorization's peak, in its units.
    const double bytes = info_[UMFPACK_PEAK_MEMORY_ESTIMATE] * info_[UMFPACK_SIZE_OF_UNIT];
    try {
      CheckFitsInMemory(bytes, "a sparse LU factorization of " + std::to_string(n) + " unknowns");
    } catch (...) {
      umfpack_di_free_symbolic(&symbolic_);
      throw;
    }
  }
  if (numeric_) umfpack_di_free_numeric(&numeric_);
  const int status = umfpack_di_numeric(ap, ai, ax, symbolic_, &numeric_, control_, info_);
  return status == UMFPACK_OK;  // UMFPACK_WARNING_singular_matrix is not OK
}

bool UmfpackLu::Solve(const Eigen::VectorXd& b, Eigen::VectorXd* x) {
  x->resize(b.size());
  return umfpack_di_solve(UMFPACK_A, ap_, ai_, ax_, x->data(), b.data(), numeric_, control_, info_) == UMFPACK_OK;
}

}  // namespace internal
}  // namespace shellspace
