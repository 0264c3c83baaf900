#include "linalg/cholmod_views.h"

#include <algorithm>
#include <cstddef>

namespace shellspace {
namespace internal {
namespace {

int Stype(StoredTriangle triangle) { return triangle == StoredTriangle::kUpper ? 1 : -1; }

}  // namespace

cholmod_sparse SymmetricView(int n, const int* p, const int* i, const double* x, StoredTriangle triangle) {
  cholmod_sparse a{};
  a.nrow = a.ncol = n;
  // (CHOLMOD rejects nzmax 0; an empty matrix still points at storage.)
  a.nzmax = std::max<std::size_t>(1, static_cast<std::size_t>(p[n]));
  a.p = const_cast<int*>(p);
  a.i = const_cast<int*>(i);
  a.x = const_cast<double*>(x);
  a.stype = Stype(triangle);
  a.itype = CHOLMOD_INT;
  a.xtype = x != nullptr ? CHOLMOD_REAL : CHOLMOD_PATTERN;
  a.dtype = CHOLMOD_DOUBLE;
  a.sorted = 1;
  a.packed = 1;
  return a;
}

cholmod_sparse SymmetricView(const Eigen::SparseMatrix<double>& a, StoredTriangle triangle) {
  cholmod_sparse view{};
  view.nrow = static_cast<std::size_t>(a.rows());
  view.ncol = static_cast<std::size_t>(a.cols());
  view.nzmax = static_cast<std::size_t>(a.nonZeros());
  view.p = const_cast<int*>(a.outerIndexPtr());
  view.i = const_cast<int*>(a.innerIndexPtr());
  view.x = const_cast<double*>(a.valuePtr());
  view.packed = a.isCompressed() ? 1 : 0;
  view.nz = a.isCompressed() ? nullptr : const_cast<int*>(a.innerNonZeroPtr());
  view.stype = Stype(triangle);
  view.itype = CHOLMOD_INT;
  view.xtype = CHOLMOD_REAL;
  view.dtype = CHOLMOD_DOUBLE;
  view.sorted = 1;
  return view;
}

cholmod_dense DenseView(double* x, int n, int num_columns) {
  cholmod_dense b{};
  b.nrow = b.d = static_cast<std::size_t>(n);
  b.ncol = static_cast<std::size_t>(num_columns);
  b.nzmax = b.nrow * b.ncol;
  b.x = x;
  b.xtype = CHOLMOD_REAL;
  b.dtype = CHOLMOD_DOUBLE;
  return b;
}

}  // namespace internal
}  // namespace shellspace
