// Internal: the memory a factorization may take, checked once its symbolic analysis
// knows the factor's size, so that a problem too large for the machine stops with an
// error naming the estimate instead of being killed by the kernel mid-factorization.
//
// The budget is the memory the system reports available (MemAvailable of
// /proc/meminfo; the free physical pages where that is missing), unless a test or a
// caller sets a limit. Cost: one read of /proc/meminfo per check.
#ifndef SHELLSPACE_SRC_LINALG_MEMORY_BUDGET_H_
#define SHELLSPACE_SRC_LINALG_MEMORY_BUDGET_H_

#include <string>

namespace shellspace {
namespace internal {

// Bytes a new allocation may take now: the limit if one is set, else the available memory.
double MemoryBudgetBytes();
// A limit in bytes replacing the system's figure (<= 0: none), process-wide.
void SetMemoryBudgetLimit(double bytes);

// Throws Error if `bytes` (the estimate of `what`, e.g. "a sparse Cholesky factor of
// 12345 unknowns") exceed the budget; the message names both figures.
void CheckFitsInMemory(double bytes, const std::string& what);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_LINALG_MEMORY_BUDGET_H_
