#include "solvers/metric_cholesky.h"

#include <algorithm>
#include <utility>

#include "core/parallel.h"
#include "linalg/cholmod_views.h"
#include "linalg/fill_ordering.h"

namespace shellspace {
namespace internal {
namespace {

// A fill-reducing order of the vertices with DOFs (their indices, first pivot first),
// computed on the vertex graph (the block pattern of M, 9x smaller than the scalar
// one): CHOLMOD's AMD, METIS or constrained nested dissection on that graph, each
// vertex's DOFs then kept together.
std::vector<int> FillReducingVertexOrder(const SystemStructure& structure, const VertexDofs& dofs,
                                         CholeskyOrdering ordering, CholmodContext* context) {
  const int m = structure.num_vertices();
  std::vector<int> vertex(m, -1), original;  // compact index of vertices with DOFs
  for (int v = 0; v < m; ++v)
    if (dofs.dims[v] > 0) vertex[v] = static_cast<int>(original.size()), original.push_back(v);
  const int n = static_cast<int>(original.size());
  std::vector<int> p(n + 1, 0), i;
  i.reserve(structure.num_blocks());
  for (int c = 0; c < n; ++c) {
    const int v = original[c];
    for (int slot = 0; slot < structure.graph().num_neighbours(v); ++slot) {
      const int u = vertex[structure.graph().neighbour(v, slot)];
      if (u >= 0 && u != c) i.push_back(u);
    }
    p[c + 1] = static_cast<int>(i.size());
  }
  i.reserve(1);  // (a view of an empty graph still points at storage)
  // Symmetric, both triangles stored: CHOLMOD reads the upper one.
  std::vector<int> order(n);
  FillReducingOrder(SymmetricView(n, p.data(), i.data(), nullptr, StoredTriangle::kUpper), ordering, context,
                    order.data());
  for (int& c : order) c = original[c];
  return order;
}

// `order` (vertices) rearranged into a postorder of the elimination tree of the vertex
// graph in that order. Each vertex's DOFs form a dense diagonal block, so the scalar
// elimination tree is the vertex tree with every vertex a chain: the expanded order is
// postordered too, as CHOLMOD's supernodal analysis needs (it would otherwise postorder
// itself and permute the matrix on every factorization).
std::vector<int> Postordered(const SystemStructure& structure, const std::vector<int>& order, CholmodContext* context) {
  const int n = static_cast<int>(order.size());
  std::vector<int> position(structure.num_vertices(), -1);
  for (int k = 0; k < n; ++k) position[order[k]] = k;
  // The upper triangle in the new order: column k lists the rows j < k, ascending.
  std::vector<int> p(n + 1, 0), i;
  i.reserve(structure.num_blocks() / 2);
  for (int k = 0; k < n; ++k) {
    const int v = order[k];
    const std::size_t first = i.size();
    for (int slot = 0; slot < structure.graph().num_neighbours(v); ++slot) {
      const int j = position[structure.graph().neighbour(v, slot)];
      if (j >= 0 && j < k) i.push_back(j);
    }
    std::sort(i.begin() + first, i.end());
    p[k + 1] = static_cast<int>(i.size());
  }
  i.reserve(1);
  std::vector<int> post(n);
  if (!EliminationTreePostorder(SymmetricView(n, p.data(), i.data(), nullptr, StoredTriangle::kUpper), context,
                                post.data()))
    return order;
  std::vector<int> result(n);
  for (int k = 0; k < n; ++k) result[k] = order[post[k]];
  return result;
}

}  // namespace

bool MetricFactorization::Factorize(const SystemStructure& structure, const VertexDofs& dofs,
                                    const SystemEvaluator& evaluator) {
  if (!cholesky_.analyzed() || dims_ != dofs.dims) {
    BuildPattern(structure, dofs);
    if (!cholesky_.Analyze(Matrix())) return false;
    dims_ = dofs.dims;
  }
  AssembleValues(dofs, evaluator);
  return cholesky_.Factorize(Matrix());
}

Eigen::VectorXd MetricFactorization::Solve(const Eigen::VectorXd& b) {
  const int n = static_cast<int>(perm_.size());
  for (int k = 0; k < n; ++k) permuted_[k] = b[perm_[k]];
  cholesky_.SolveOnThreads(permuted_.data(), permuted_.data());
  Eigen::VectorXd x(n);
  for (int k = 0; k < n; ++k) x[perm_[k]] = permuted_[k];
  return x;
}

void MetricFactorization::BuildPattern(const SystemStructure& structure, const VertexDofs& dofs) {
  const std::vector<int> order = Postordered(
      structure, FillReducingVertexOrder(structure, dofs, ordering_, cholesky_.context()), cholesky_.context());
  const ElementGraph& graph = structure.graph();
  const int m = structure.num_vertices();
  std::vector<int> position(m, -1);
  for (int k = 0; k < static_cast<int>(order.size()); ++k) position[order[k]] = k;
  order_ = order;
  first_dof_.assign(m, -1);
  perm_.clear();
  for (int v : order) {
    first_dof_[v] = static_cast<int>(perm_.size());
    for (int d = 0; d < dofs.dims[v]; ++d) perm_.push_back(dofs.offset[v] + d);
  }
  permuted_.resize(perm_.size());
  entry_start_.assign(order.size() + 1, 0);
  entry_block_.clear();
  entry_vertex_.clear();
  entry_row_.clear();
  std::vector<std::pair<int, int>> below;  // (position, block)
  for (int k = 0; k < static_cast<int>(order.size()); ++k) {
    const int v = order[k];
    below.clear();
    int diagonal = -1;
    for (int slot = 0; slot < graph.num_neighbours(v); ++slot) {
      const int u = graph.neighbour(v, slot);
      if (u == v) diagonal = graph.neighbour_begin(v) + slot;
      if (position[u] > k) below.push_back({position[u], graph.neighbour_begin(u) + graph.FindSlot(u, v)});
    }
    std::sort(below.begin(), below.end());
    entry_block_.push_back(diagonal);
    entry_vertex_.push_back(v);
    entry_row_.push_back(0);
    int row = 0;
    for (const auto& [pos, block] : below) {
      entry_block_.push_back(block);
      entry_vertex_.push_back(order[pos]);
      entry_row_.push_back(row);
      row += dofs.dims[order[pos]];
    }
    entry_start_[k + 1] = static_cast<int>(entry_block_.size());
  }
  // Column pointers and row indices.
  lp_.assign(perm_.size() + 1, 0);
  li_.clear();
  for (int k = 0; k < static_cast<int>(order.size()); ++k) {
    const int v = order[k];
    for (int j = 0; j < dofs.dims[v]; ++j) {
      for (int d = j; d < dofs.dims[v]; ++d) li_.push_back(first_dof_[v] + d);
      for (int e = entry_start_[k] + 1; e < entry_start_[k + 1]; ++e)
        for (int d = 0; d < dofs.dims[entry_vertex_[e]]; ++d) li_.push_back(first_dof_[entry_vertex_[e]] + d);
      lp_[first_dof_[v] + j + 1] = static_cast<int>(li_.size());
    }
  }
  lx_.assign(li_.size(), 0.0);
}

void MetricFactorization::AssembleValues(const VertexDofs& dofs, const SystemEvaluator& evaluator) {
  using Block = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>;
  ParallelFor(evaluator.num_threads(), static_cast<int>(order_.size()), [&](int, int begin, int end) {
    for (int k = begin; k < end; ++k) {
      const int v = order_[k], dv = dofs.dims[v];
      const Eigen::Matrix3d& pv = dofs.basis[v];
      for (int e = entry_start_[k]; e < entry_start_[k + 1]; ++e) {
        const int u = entry_vertex_[e], du = dofs.dims[u];
        // Block (u, v) of -M, reduced: rows u's DOFs, columns v's.
        const Eigen::Matrix3d reduced = -(dofs.basis[u].transpose() * Block(evaluator.block(entry_block_[e])) * pv);
        for (int j = 0; j < dv; ++j) {
          double* column = lx_.data() + lp_[first_dof_[v] + j];
          if (e == entry_start_[k]) {
            for (int d = j; d < dv; ++d) column[d - j] = reduced(d, j);
          } else {
            double* rows = column + (dv - j) + entry_row_[e];
            for (int d = 0; d < du; ++d) rows[d] = reduced(d, j);
          }
        }
      }
    }
  });
}

}  // namespace internal
}  // namespace shellspace
