#include "linalg/fill_ordering.h"

#include <numeric>
#include <vector>

namespace shellspace {
namespace internal {

CholeskyOrdering CholeskyOrderingOf(FillOrdering ordering) {
  switch (ordering) {
    case FillOrdering::kAmd:
      return CholeskyOrdering::kAmd;
    case FillOrdering::kMetis:
      return CholeskyOrdering::kMetis;
    case FillOrdering::kNestedDissection:
      return CholeskyOrdering::kNestedDissection;
    case FillOrdering::kAutomatic:
      break;
  }
  return CholeskyOrdering::kCholmodDefault;
}

int CholmodOrdering(CholeskyOrdering ordering) {
  switch (ordering) {
    case CholeskyOrdering::kNatural:
      return CHOLMOD_NATURAL;
    case CholeskyOrdering::kAmd:
      return CHOLMOD_AMD;
    case CholeskyOrdering::kMetis:
      return CHOLMOD_METIS;
    case CholeskyOrdering::kNestedDissection:
      return CHOLMOD_NESDIS;
    case CholeskyOrdering::kCholmodDefault:
      break;
  }
  return -1;
}

bool FillReducingOrder(const cholmod_sparse& pattern, CholeskyOrdering ordering, CholmodContext* context,
                       int* order) {
  const int n = static_cast<int>(pattern.nrow);
  cholmod_sparse* a = const_cast<cholmod_sparse*>(&pattern);
  CholmodContext::Serial serial(1);
  bool ok = false;
  switch (ordering) {
    case CholeskyOrdering::kAmd:
      ok = cholmod_amd(a, nullptr, 0, order, context->get()) != 0;
      break;
    case CholeskyOrdering::kMetis:
      ok = cholmod_metis(a, nullptr, 0, 0, order, context->get()) != 0;
      break;
    case CholeskyOrdering::kNestedDissection: {
      std::vector<int> cparent(n), cmember(n);
      ok = cholmod_nested_dissection(a, nullptr, 0, order, cparent.data(), cmember.data(), context->get()) >= 0;
      break;
    }
    case CholeskyOrdering::kNatural:
    case CholeskyOrdering::kCholmodDefault:
      break;
  }
  if (!ok) std::iota(order, order + n, 0);
  return ok || ordering == CholeskyOrdering::kNatural;
}

bool EliminationTreePostorder(const cholmod_sparse& upper, CholmodContext* context, int* post) {
  const int n = static_cast<int>(upper.nrow);
  if (n == 0) return false;
  std::vector<int> parent(n);
  return cholmod_etree(const_cast<cholmod_sparse*>(&upper), parent.data(), context->get()) &&
         cholmod_postorder(parent.data(), n, nullptr, post, context->get()) == n;
}

}  // namespace internal
}  // namespace shellspace
