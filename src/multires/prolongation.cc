#include "multires/prolongation.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "linalg/cholmod_views.h"
#include "linalg/supernodal_cholesky.h"

namespace shellspace {
namespace internal {
namespace {

// The harmonic extension's edge weights are clamped to this fraction of the mean
// positive cotangent weight: obtuse triangles give negative cotangent weights, with
// which L_rr need not be positive definite; the floor keeps it an M-matrix.
constexpr double kWeightFloor = 1e-2;

}  // namespace

Prolongation::Prolongation(const Topology& fine, const MeshLevel& coarse, const Positions& reference)
    : fine_(fine), num_coarse_(coarse.topology.num_vertices), fine_vertex_(coarse.fine_vertex) {
  const int n = fine.num_vertices;
  if (static_cast<int>(fine_vertex_.size()) != num_coarse_)
    throw Error("prolongation: the coarse level maps " + std::to_string(fine_vertex_.size()) + " vertices, it has " +
                std::to_string(num_coarse_));
  std::vector<int> coarse_of(n, -1);
  for (int i = 0; i < num_coarse_; ++i) {
    const int v = fine_vertex_[i];
    if (v < 0 || v >= n || coarse_of[v] >= 0) throw Error("prolongation: the fine-vertex map is not injective into the fine mesh");
    coarse_of[v] = i;
  }
  std::vector<int> removed_index(n, -1);
  for (int v = 0; v < n; ++v)
    if (coarse_of[v] < 0) removed_index[v] = static_cast<int>(removed_.size()), removed_.push_back(v);

  vertex_faces_.assign(n, {});
  for (int f = 0; f < fine.num_faces(); ++f)
    for (int c = 0; c < 3; ++c) vertex_faces_[fine.faces(f, c)].push_back(f);
  std::vector<std::vector<int>> neighbours(n);
  for (const auto& [u, v] : fine.edges) neighbours[u].push_back(v), neighbours[v].push_back(u);
  tangent_neighbour_.assign(n, -1);
  for (int v = 0; v < n; ++v)
    if (!neighbours[v].empty()) tangent_neighbour_[v] = neighbours[v].front();

  if (coarse.from_subdivision) {
    for (int v : removed_) {
      std::array<int, 2> parents{-1, -1};
      int count = 0;
      for (int u : neighbours[v])
        if (coarse_of[u] >= 0) {
          if (count < 2) parents[count] = u;
          ++count;
        }
      if (count != 2)
        throw Error("prolongation: fine vertex " + std::to_string(v) + " of a subdivision level neighbours " +
                    std::to_string(count) + " coarse vertices, not the two of its edge");
      parents_.push_back(parents);
    }
    return;
  }

  // Decimated level: cotangent weights of the reference shape, clamped.
  if (reference.rows() != n) throw Error("prolongation: the reference shape has the wrong number of vertices");
  std::vector<double> weight(fine.edges.size(), 0.0);
  auto edge_index = [&fine](int u, int v) {
    const std::array<int, 2> key{std::min(u, v), std::max(u, v)};
    return static_cast<int>(std::lower_bound(fine.edges.begin(), fine.edges.end(), key) - fine.edges.begin());
  };
  for (int f = 0; f < fine.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int i = fine.faces(f, c), j = fine.faces(f, (c + 1) % 3), k = fine.faces(f, (c + 2) % 3);
      const Eigen::Vector3d a = reference.row(i) - reference.row(k), b = reference.row(j) - reference.row(k);
      const double cross = a.cross(b).norm();
      if (cross > 0.0) weight[edge_index(i, j)] += 0.5 * a.dot(b) / cross;
    }
  }
  double mean = 0.0;
  int positive = 0;
  for (double w : weight)
    if (w > 0.0 && std::isfinite(w)) mean += w, ++positive;
  const double floor = positive > 0 ? kWeightFloor * mean / positive : 1.0;
  for (double& w : weight) w = std::isfinite(w) ? std::max(w, floor) : floor;

  const int r = static_cast<int>(removed_.size());
  std::vector<Eigen::Triplet<double>> rr, rs;
  std::vector<double> diagonal(r, 0.0);
  for (size_t e = 0; e < fine.edges.size(); ++e) {
    const auto [u, v] = fine.edges[e];
    const double w = weight[e];
    for (const auto& [p, q] : {std::array<int, 2>{u, v}, std::array<int, 2>{v, u}}) {
      if (removed_index[p] < 0) continue;
      diagonal[removed_index[p]] += w;
      if (removed_index[q] >= 0) {
        if (removed_index[p] < removed_index[q]) rr.emplace_back(removed_index[p], removed_index[q], -w);
      } else {
        rs.emplace_back(removed_index[p], coarse_of[q], w);
      }
    }
  }
  for (int i = 0; i < r; ++i) rr.emplace_back(i, i, diagonal[i]);
  l_rr_upper_.resize(r, r);
  l_rr_upper_.setFromTriplets(rr.begin(), rr.end());
  l_rr_upper_.makeCompressed();
  l_rs_.resize(r, num_coarse_);
  l_rs_.setFromTriplets(rs.begin(), rs.end());
  if (r == 0) return;
  cholesky_ = std::make_unique<SupernodalCholesky>();
  const cholmod_sparse view = SymmetricView(l_rr_upper_, StoredTriangle::kUpper);
  if (!cholesky_->Analyze(view) || !cholesky_->Factorize(view))
    throw Error("prolongation: the harmonic extension's Laplacian does not factorize (a component without a coarse "
                "vertex?)");
}

Prolongation::~Prolongation() = default;

Positions Prolongation::Restrict(const Positions& fine) const {
  Positions coarse(num_coarse_, 3);
  for (int i = 0; i < num_coarse_; ++i) coarse.row(i) = fine.row(fine_vertex_[i]);
  return coarse;
}

Positions Prolongation::Extend(const Positions& coarse) const {
  if (coarse.rows() != num_coarse_) throw Error("prolongation: a coarse shape has the wrong number of vertices");
  Positions fine(fine_.num_vertices, 3);
  for (int i = 0; i < num_coarse_; ++i) fine.row(fine_vertex_[i]) = coarse.row(i);
  const int r = static_cast<int>(removed_.size());
  if (!parents_.empty()) {
    for (int i = 0; i < r; ++i) fine.row(removed_[i]) = 0.5 * (fine.row(parents_[i][0]) + fine.row(parents_[i][1]));
    return fine;
  }
  if (r == 0) return fine;
  Eigen::VectorXd rhs(r), x(r);
  for (int c = 0; c < 3; ++c) {
    rhs = l_rs_ * coarse.col(c);
    cholesky_->Solve(rhs.data(), x.data());
    for (int i = 0; i < r; ++i) fine(removed_[i], c) = x[i];
  }
  return fine;
}

Eigen::Matrix3d Prolongation::Frame(const Positions& x, int v) const {
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  for (int f : vertex_faces_[v]) {
    const Eigen::Vector3d p0 = x.row(fine_.faces(f, 0)), p1 = x.row(fine_.faces(f, 1)), p2 = x.row(fine_.faces(f, 2));
    normal += (p1 - p0).cross(p2 - p0);
  }
  const int u = tangent_neighbour_[v];
  const double scale = u >= 0 ? (x.row(u) - x.row(v)).squaredNorm() : 0.0;
  // A degenerate neighbourhood has no frame: the detail stays in global coordinates.
  if (!(normal.norm() > 1e-12 * scale) || scale == 0.0) return Eigen::Matrix3d::Identity();
  normal.normalize();
  Eigen::Vector3d tangent = (x.row(u) - x.row(v)).transpose();
  tangent -= tangent.dot(normal) * normal;
  if (!(tangent.squaredNorm() > 1e-12 * scale)) return Eigen::Matrix3d::Identity();
  tangent.normalize();
  Eigen::Matrix3d frame;
  frame << tangent, normal.cross(tangent), normal;
  return frame;
}

Positions Prolongation::Detail(const Positions& fine, DetailTransfer transfer) const {
  if (fine.rows() != fine_.num_vertices) throw Error("prolongation: a fine shape has the wrong number of vertices");
  Positions detail = Positions::Zero(fine_.num_vertices, 3);
  if (transfer == DetailTransfer::kNone) return detail;
  const Positions base = Extend(Restrict(fine));
  for (int v : removed_) {
    const Eigen::Vector3d d = (fine.row(v) - base.row(v)).transpose();
    const Eigen::Vector3d local = transfer == DetailTransfer::kGlobal ? d : Eigen::Vector3d(Frame(base, v).transpose() * d);
    detail.row(v) = local.transpose();
  }
  return detail;
}

Positions Prolongation::Prolong(const Positions& coarse, const Positions& detail, DetailTransfer transfer) const {
  const Positions base = Extend(coarse);
  Positions fine = base;
  if (transfer == DetailTransfer::kNone) return fine;
  for (int v : removed_) {
    const Eigen::Vector3d l = detail.row(v).transpose();
    const Eigen::Vector3d d = transfer == DetailTransfer::kGlobal ? l : Eigen::Vector3d(Frame(base, v) * l);
    fine.row(v) += d.transpose();
  }
  return fine;
}

Path ProlongPath(const Prolongation& prolongation, const Path& coarse, const Positions& a, const Positions& b,
                 DetailTransfer transfer) {
  const int num_steps = static_cast<int>(coarse.size()) - 1;
  const Positions detail_a = prolongation.Detail(a, transfer), detail_b = prolongation.Detail(b, transfer);
  Path fine(num_steps + 1);
  fine.front() = a;
  fine.back() = b;
  for (int k = 1; k < num_steps; ++k) {
    const double t = double(k) / num_steps;
    fine[k] = prolongation.Prolong(coarse[k], (1.0 - t) * detail_a + t * detail_b, transfer);
  }
  return fine;
}

}  // namespace internal
}  // namespace shellspace
