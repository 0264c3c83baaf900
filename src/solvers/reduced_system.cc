#include "solvers/reduced_system.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "solvers/rounding_floor.h"

namespace shellspace {
namespace internal {

bool IsFixed(const std::vector<bool>& fixed, int v) { return !fixed.empty() && fixed[v]; }

// |F|_inf over the coordinates of the non-fixed vertices.
double ResidualNorm(const Eigen::VectorXd& f, const std::vector<bool>& fixed) {
  double norm = 0.0;
  for (Eigen::Index v = 0; v < f.size() / 3; ++v)
    if (!IsFixed(fixed, static_cast<int>(v)))
      norm = std::max({norm, std::abs(f[3 * v]), std::abs(f[3 * v + 1]), std::abs(f[3 * v + 2])});
  return norm;
}

// 1/2 |F|^2 over the same coordinates (the merit function of the line search).
double Merit(const Eigen::VectorXd& f, const std::vector<bool>& fixed) {
  double sum = 0.0;
  for (Eigen::Index v = 0; v < f.size() / 3; ++v)
    if (!IsFixed(fixed, static_cast<int>(v))) sum += f.segment<3>(3 * v).squaredNorm();
  return 0.5 * sum;
}

std::string Format(const char* format, double value) {
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), format, value);
  return buffer;
}

// -Q^T F for the DOFs `rows` (Q their bases).
Eigen::VectorXd NegativeReducedResidual(const VertexDofs& rows, const Eigen::VectorXd& f) {
  Eigen::VectorXd rhs(rows.num_dofs);
  for (int a = 0; a < static_cast<int>(rows.dims.size()); ++a) {
    const Eigen::Vector3d fa = f.segment<3>(3 * a);
    for (int ii = 0; ii < rows.dims[a]; ++ii) rhs[rows.offset[a] + ii] = -rows.basis[a].col(ii).dot(fa);
  }
  return rhs;
}

// How well Q^T F = 0 determines F = 0, for Q = `dofs` (the coordinates kept as
// equations; fixed vertices have none). F is orthogonal to the rigid motions at s_k
// that vanish on the fixed vertices, k of them per component, and the gauge drops k
// coordinates per component; Q^T F = 0 implies F = 0 iff G = N^T D is non-singular,
// N the k rigid fields restricted to the free coordinates, D the dropped coordinate
// directions. Returns min over components of sigma_min(G) / sigma_max(G) (1 where
// nothing is dropped; 0 if the counts differ), rotations scaled by the component size.
double GaugeEquivalence(const Topology& topology, const Positions& current, const std::vector<bool>& fixed,
                        const VertexDofs& dofs) {
  using Matrix36 = Eigen::Matrix<double, 3, 6>;
  std::vector<std::vector<int>> members(topology.num_components);
  for (int v = 0; v < topology.num_vertices; ++v) members[topology.vertex_component[v]].push_back(v);
  double worst = 1.0;
  for (const std::vector<int>& vertices : members) {
    Eigen::RowVector3d centroid = Eigen::RowVector3d::Zero();
    Eigen::AlignedBox3d box;
    for (int v : vertices) {
      centroid += current.row(v);
      box.extend(current.row(v).transpose());
    }
    centroid /= static_cast<double>(vertices.size());
    const double size = std::max(box.diagonal().norm(), 1e-300);
    auto rigid = [&](int v) {  // the 6 rigid fields at vertex v: translations, rotations / size
      Matrix36 r;
      const Eigen::Vector3d x = (current.row(v) - centroid).transpose() / size;
      r.leftCols<3>().setIdentity();
      r.rightCols<3>() << 0, x.z(), -x.y(), -x.z(), 0, x.x(), x.y(), -x.x(), 0;  // w x x = -[x]_x w
      return r;
    };
    std::vector<int> fixed_vertices;
    int dropped = 0;
    for (int v : vertices) {
      if (IsFixed(fixed, v))
        fixed_vertices.push_back(v);
      else
        dropped += 3 - dofs.dims[v];
    }
    // N: the rigid motions that vanish on the fixed vertices.
    Eigen::MatrixXd null_space = Eigen::MatrixXd::Identity(6, 6);
    if (!fixed_vertices.empty()) {
      Eigen::MatrixXd on_fixed(3 * fixed_vertices.size(), 6);
      for (std::size_t i = 0; i < fixed_vertices.size(); ++i) on_fixed.middleRows<3>(3 * i) = rigid(fixed_vertices[i]);
      const Eigen::JacobiSVD<Eigen::MatrixXd> svd(on_fixed, Eigen::ComputeFullV);
      const Eigen::VectorXd& sigma = svd.singularValues();
      int rank = 0;
      while (rank < sigma.size() && sigma[rank] > 1e-9 * sigma[0]) ++rank;
      null_space = svd.matrixV().rightCols(6 - rank);
    }
    if (dropped != null_space.cols()) return 0.0;
    if (dropped == 0) continue;
    Eigen::MatrixXd g(dropped, dropped);
    int row = 0;
    for (int v : vertices) {
      if (IsFixed(fixed, v)) continue;
      for (int d = dofs.dims[v]; d < 3; ++d) g.row(row++) = dofs.basis[v].col(d).transpose() * rigid(v) * null_space;
    }
    const Eigen::VectorXd sigma = Eigen::JacobiSVD<Eigen::MatrixXd>(g).singularValues();
    worst = std::min(worst, sigma[sigma.size() - 1] / sigma[0]);
  }
  return worst;
}

// UnknownRoundingFloor of max_i sum_j |M_ij| |y_j| over the rows of the non-fixed
// vertices, the row sums taken over M's 3 x 3 blocks.
double RoundingFloor(const SystemEvaluator& evaluator, const double* y, const std::vector<bool>& fixed) {
  const ElementGraph& graph = evaluator.structure().graph();
  double floor = 0.0;
  for (int a = 0; a < graph.num_vertices(); ++a) {
    if (IsFixed(fixed, a)) continue;
    double row[3] = {0, 0, 0};
    for (int slot = 0; slot < graph.num_neighbours(a); ++slot) {
      const double* block = evaluator.block(graph.neighbour_begin(a) + slot);
      const double* yb = y + 3 * graph.neighbour(a, slot);
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) row[r] += std::abs(block[3 * r + c]) * std::abs(yb[c]);
    }
    floor = std::max({floor, row[0], row[1], row[2]});
  }
  return UnknownRoundingFloor(floor);
}

bool AcceptIterate(const SystemEvaluator& evaluator, const std::vector<bool>& fixed, Positions* trial, Positions* y,
                   ExtrapolationReport* report) {
  y->swap(*trial);
  report->residual = ResidualNorm(evaluator.residual(), fixed);
  report->residual_history.push_back(report->residual);
  if (report->residual > report->tolerance) return false;
  report->converged = true;
  report->termination = Termination::kConverged;
  report->message = "converged";
  return true;
}

}  // namespace internal
}  // namespace shellspace
