// Internal: CHOLMOD views of shellspace's matrices and vectors, without copies.
//
// A view points into the caller's arrays (which must outlive it and stay unchanged
// while CHOLMOD reads them); CHOLMOD only reads through a view given as input. Sparse
// views are compressed-column, real double with int indices, row indices sorted
// within each column. A symmetric matrix is handed to CHOLMOD as one stored triangle
// (StoredTriangle: the entries on the other side, if any are stored, are ignored).
#ifndef SHELLSPACE_SRC_LINALG_CHOLMOD_VIEWS_H_
#define SHELLSPACE_SRC_LINALG_CHOLMOD_VIEWS_H_

#include <Eigen/SparseCore>
#include <cholmod.h>

namespace shellspace {
namespace internal {

// The triangle CHOLMOD reads of a symmetric matrix (cholmod_sparse::stype 1 or -1).
enum class StoredTriangle { kUpper, kLower };

// The symmetric n x n matrix of column pointers p[0..n], row indices i[0..p[n]) and
// values x (nullptr: a pattern only), packed.
cholmod_sparse SymmetricView(int n, const int* p, const int* i, const double* x, StoredTriangle triangle);

// The symmetric matrix `a` (column-major, compressed or not).
cholmod_sparse SymmetricView(const Eigen::SparseMatrix<double>& a, StoredTriangle triangle);

// The column vector x[0..n).
cholmod_dense DenseView(double* x, int n, int num_columns = 1);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_LINALG_CHOLMOD_VIEWS_H_
