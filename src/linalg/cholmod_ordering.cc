#include "linalg/cholmod_ordering.h"

#include <cholmod.h>

namespace shellspace {
namespace internal {

int CholmodOrdering(FillOrdering ordering) {
  switch (ordering) {
    case FillOrdering::kAmd: return CHOLMOD_AMD;
    case FillOrdering::kMetis: return CHOLMOD_METIS;
    case FillOrdering::kNestedDissection: return CHOLMOD_NESDIS;
    case FillOrdering::kAutomatic: break;
  }
  return -1;
}

}  // namespace internal
}  // namespace shellspace
