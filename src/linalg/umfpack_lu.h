// Internal: the sparse LU factorization of a square matrix by UMFPACK, its symbolic
// analysis kept across numeric factorizations.
//
// Usage:
//   UmfpackLu lu;
//   if (!lu.Factorize(n, ap, ai, ax)) { ... singular ... }   // analysis on the first call
//   lu.Solve(b, x);                                        // x = A^{-1} b
//
// Conventions: A is n x n compressed-column (column pointers ap[0..n], row indices ai,
// values ax; int indices, real double), every matrix passed with the pattern of the
// first. The arrays must stay alive and unchanged until the next Factorize: Solve
// reads them. UMFPACK chooses its strategy itself (symmetric for a structurally
// symmetric A); the fill-reducing ordering is METIS where UMFPACK has it, else AMD.
// Without iterative refinement by default: a Newton iteration corrects the solve's
// error in its next step.
//
// Cost: the analysis orders the pattern once; a numeric factorization costs the LU's
// flops (dense BLAS 3 kernels within UMFPACK's frontal matrices), a solve reads L and
// U once. Not thread safe.
#ifndef SHELLSPACE_SRC_LINALG_UMFPACK_LU_H_
#define SHELLSPACE_SRC_LINALG_UMFPACK_LU_H_

#include <Eigen/Core>
#include <umfpack.h>

namespace shellspace {
namespace internal {

class UmfpackLu {
 public:
  // `refinement_steps`: UMFPACK's iterative refinement steps per solve.
  explicit UmfpackLu(int refinement_steps = 0);
  ~UmfpackLu();
  UmfpackLu(const UmfpackLu&) = delete;
  UmfpackLu& operator=(const UmfpackLu&) = delete;

  // The symbolic analysis on the first call, the numeric factorization on every call.
  // False if UMFPACK fails or A is singular; throws Error if the first factorization
  // would not fit in memory (memory_budget.h).
  bool Factorize(int n, const int* ap, const int* ai, const double* ax);
  // x = A^{-1} b for the last factorized A; false if UMFPACK fails.
  bool Solve(const Eigen::VectorXd& b, Eigen::VectorXd* x);
  // UMFPACK's estimate of the reciprocal condition number of the last factorization.
  double rcond() const { return info_[UMFPACK_RCOND]; }

 private:
  double control_[UMFPACK_CONTROL];
  double info_[UMFPACK_INFO];
  void* symbolic_ = nullptr;
  void* numeric_ = nullptr;
  const int *ap_ = nullptr, *ai_ = nullptr;
  const double* ax_ = nullptr;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_LINALG_UMFPACK_LU_H_
