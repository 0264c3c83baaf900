// Internal: a FillOrdering as CHOLMOD's ordering method, for the solvers that set
// cholmod_common::method[0].ordering themselves.
#ifndef SHELLSPACE_SRC_CHOLMOD_ORDERING_H_
#define SHELLSPACE_SRC_CHOLMOD_ORDERING_H_

#include "shellspace/interpolation.h"

namespace shellspace {
namespace internal {

// CHOLMOD_AMD, CHOLMOD_METIS or CHOLMOD_NESDIS; -1 for kAutomatic (CHOLMOD's own
// choice among its default methods).
int CholmodOrdering(FillOrdering ordering);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CHOLMOD_ORDERING_H_
