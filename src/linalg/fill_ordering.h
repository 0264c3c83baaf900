// Internal: fill-reducing orderings and elimination-tree postorders of symmetric
// sparsity patterns, by CHOLMOD.
//
// CholeskyOrdering names CHOLMOD's orderings inside linalg (the CHOLMOD integers stay
// in fill_ordering.cc). An order lists the pivots: order[k] is the index of the k-th
// pivot (the row/column of the original matrix). Cost: AMD is about linear in the
// pattern's size; METIS and CHOLMOD's constrained nested dissection (NESDIS) take
// several times longer and usually give less fill on meshes.
#ifndef SHELLSPACE_SRC_LINALG_FILL_ORDERING_H_
#define SHELLSPACE_SRC_LINALG_FILL_ORDERING_H_

#include <cholmod.h>

#include "linalg/cholmod_context.h"
#include "shellspace/interpolation.h"

namespace shellspace {
namespace internal {

enum class CholeskyOrdering {
  kCholmodDefault,    // chosen by cholmod_analyze (AMD, METIS where AMD fills too much)
  kNatural,           // the matrix's own order (the caller permuted it)
  kAmd,               // approximate minimum degree
  kMetis,             // METIS nested dissection
  kNestedDissection,  // CHOLMOD's constrained nested dissection (METIS-based)
};

// The library's public ordering option as a CholeskyOrdering (kAutomatic: kCholmodDefault).
CholeskyOrdering CholeskyOrderingOf(FillOrdering ordering);

// The CHOLMOD ordering constant (CHOLMOD_AMD, ...) of `ordering`, for
// cholmod_common::method[].ordering; -1 for kCholmodDefault.
int CholmodOrdering(CholeskyOrdering ordering);

// order[0..n) = a fill-reducing order of the n x n symmetric `pattern` (a view,
// linalg/cholmod_views.h; its stype's triangle is read) by kAmd, kMetis or
// kNestedDissection; kNatural gives the identity. False, order the identity, if
// CHOLMOD fails or for kCholmodDefault (which only cholmod_analyze applies).
bool FillReducingOrder(const cholmod_sparse& pattern, CholeskyOrdering ordering, CholmodContext* context,
                       int* order);

// post[0..n) = a postorder of the elimination tree of the n x n symmetric `upper`
// (upper triangle stored, stype 1; the matrix in its pivot order): post[k] is the k-th
// column in postorder, so that every subtree's columns are contiguous and each node
// follows its descendants. False if CHOLMOD fails.
bool EliminationTreePostorder(const cholmod_sparse& upper, CholmodContext* context, int* post);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_LINALG_FILL_ORDERING_H_
