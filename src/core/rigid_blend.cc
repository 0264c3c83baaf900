#include "shellspace/rigid_blend.h"

#include <algorithm>
#include <cmath>
#include <string>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <Eigen/SparseCore>

#include "core/triangle_geometry.h"
#include "linalg/cholmod_views.h"
#include "linalg/supernodal_cholesky.h"

namespace shellspace {
namespace {

// Of the Laplacian's mean diagonal: pins each component's translation (the fit of
// edges leaves it free) without visibly changing the fit.
constexpr double kTranslationWeight = 1e-8;
constexpr int kTranslationSolves = 3;

// The frame of triangle f: its two edges from vertex 0 and its unit normal.
Eigen::Matrix3d TriangleFrame(const Positions& x, const Topology& topology, int f) {
  const Eigen::Vector3d p0 = x.row(topology.faces(f, 0)), p1 = x.row(topology.faces(f, 1)),
                        p2 = x.row(topology.faces(f, 2));
  Eigen::Matrix3d frame;
  frame.col(0) = p1 - p0;
  frame.col(1) = p2 - p0;
  frame.col(2) = frame.col(0).cross(frame.col(1)).normalized();
  return frame;
}

// The rotation closest to m in the Frobenius norm (polar decomposition).
Eigen::Matrix3d NearestRotation(const Eigen::Matrix3d& m) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d u = svd.matrixU();
  if ((u * svd.matrixV().transpose()).determinant() < 0.0) u.col(2) *= -1.0;
  return u * svd.matrixV().transpose();
}

Eigen::Vector3d RotationVector(const Eigen::Matrix3d& rotation) {
  const Eigen::AngleAxisd angle_axis(rotation);  // angle in [0, pi]
  return angle_axis.angle() * angle_axis.axis();
}

Eigen::Matrix3d Rotation(const Eigen::Vector3d& w) {
  const double angle = w.norm();
  if (angle == 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, w / angle).toRotationMatrix();
}

// The rotations R_f(t) of the faces at t from their rotations R_f at t = 1: for each
// hinge (f, g), R_g(t) = R_f(t) exp(t q_fg) with q_fg the rotation vector of R_f^T R_g
// (the turn from one face to the next in f's own frame, small on any mesh), in the
// least-squares sense over 3 x 3 matrices, each component anchored at its least
// rotated face s by R_s(t) = exp(t log R_s); then each matrix's nearest rotation. The
// turns add up along the mesh, so a cylinder twisted by 2 pi turns by pi at t = 1/2
// where each face's own rotation vector (at most pi long) would not say which way;
// in the faces' own frames the turns do not mix with the shapes' rotation as a whole
// (linear rotation-invariant coordinates, Lipman et al. 2005).
class FaceRotations {
 public:
  FaceRotations(const Topology& topology, const std::vector<Eigen::Matrix3d>& rotation)
      : topology_(topology), rotation_(rotation) {
    const int num_faces = topology.num_faces();
    for (const Hinge& h : topology.hinges)
      turn_.push_back(RotationVector(rotation[h.face0].transpose() * rotation[h.face1]));
    // One anchor per component (components through hinges).
    std::vector<bool> reached(num_faces, false);
    std::vector<std::vector<int>> neighbours(num_faces);
    for (const Hinge& h : topology.hinges) neighbours[h.face0].push_back(h.face1), neighbours[h.face1].push_back(h.face0);
    std::vector<double> angle(num_faces);
    for (int f = 0; f < num_faces; ++f) angle[f] = RotationVector(rotation[f]).norm();
    for (int f = 0; f < num_faces; ++f) {
      if (reached[f]) continue;
      int anchor = f;
      std::vector<int> stack = {f};
      reached[f] = true;
      while (!stack.empty()) {
        const int g = stack.back();
        stack.pop_back();
        if (angle[g] < angle[anchor]) anchor = g;
        for (int e : neighbours[g])
          if (!reached[e]) reached[e] = true, stack.push_back(e);
      }
      anchors_.push_back(anchor);
    }
  }

  std::vector<Eigen::Matrix3d> At(double t) const {
    const int num_faces = topology_.num_faces();
    // Normal equations of sum_hinges |X_g - X_f Q|^2 + sum_anchors |X_s - R_s(t)|^2 in
    // the transposes Y = X^T (Y_g - Q^T Y_f), whose columns are independent: 3
    // unknowns per face.
    std::vector<Eigen::Triplet<double>> triplets;
    std::vector<double> degree(num_faces, 0.0);
    for (size_t i = 0; i < topology_.hinges.size(); ++i) {
      const int f = topology_.hinges[i].face0, g = topology_.hinges[i].face1;
      const Eigen::Matrix3d q = Rotation(-t * turn_[i]);  // Q^T
      degree[f] += 1.0, degree[g] += 1.0;
      // Off-diagonal block (g, f) = -Q^T, stored in the upper triangle as (min, max).
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) {
          if (g < f) triplets.emplace_back(3 * g + r, 3 * f + c, -q(r, c));
          else triplets.emplace_back(3 * f + c, 3 * g + r, -q(r, c));
        }
    }
    Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(3 * num_faces, 3);
    for (int s : anchors_) {
      degree[s] += 1.0;
      rhs.middleRows<3>(3 * s) = Rotation(-t * RotationVector(rotation_[s]));  // R_s(t)^T
    }
    for (int f = 0; f < num_faces; ++f)
      for (int r = 0; r < 3; ++r) triplets.emplace_back(3 * f + r, 3 * f + r, degree[f]);
    Eigen::SparseMatrix<double> upper(3 * num_faces, 3 * num_faces);
    upper.setFromTriplets(triplets.begin(), triplets.end());
    upper.makeCompressed();
    if (!cholesky_.analyzed()) {
      const cholmod_sparse pattern = internal::SymmetricView(upper, internal::StoredTriangle::kUpper);
      if (!cholesky_.Analyze(pattern)) throw Error("rigid blend: the analysis of the rotations' system failed");
    }
    const cholmod_sparse view = internal::SymmetricView(upper, internal::StoredTriangle::kUpper);
    if (!cholesky_.Factorize(view)) throw Error("rigid blend: the rotations' system does not factorize");
    cholesky_.SolveColumns(rhs.data(), 3);
    std::vector<Eigen::Matrix3d> rotations(num_faces);
    for (int f = 0; f < num_faces; ++f) rotations[f] = NearestRotation(rhs.middleRows<3>(3 * f)).transpose();
    return rotations;
  }

 private:
  const Topology& topology_;
  const std::vector<Eigen::Matrix3d>& rotation_;
  std::vector<Eigen::Vector3d> turn_;  // per hinge
  std::vector<int> anchors_;
  mutable internal::SupernodalCholesky cholesky_;
};

}  // namespace

Path RigidBlendPath(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                    const std::vector<bool>& fixed) {
  const int n = topology.num_vertices, num_faces = topology.num_faces();
  if (a.rows() != n || b.rows() != n)
    throw Error("rigid blend: A and B need the topology's " + std::to_string(n) + " vertices");
  if (num_steps < 1) throw Error("rigid blend: K must be at least 1");
  if (!fixed.empty() && static_cast<int>(fixed.size()) != n)
    throw Error("rigid blend: the fixed-vertex mask needs one entry per vertex");

  // Per face: the rotation and stretch of the map from A's frame onto B's.
  std::vector<Eigen::Matrix3d> rotation(num_faces), stretch(num_faces);
  for (int f = 0; f < num_faces; ++f) {
    if (!(internal::TriangleArea(topology, a, f) > 0.0) || !(internal::TriangleArea(topology, b, f) > 0.0))
      throw Error("rigid blend: triangle " + std::to_string(f) + " has no area in A or B");
    const Eigen::Matrix3d map = TriangleFrame(b, topology, f) * TriangleFrame(a, topology, f).inverse();
    rotation[f] = NearestRotation(map);
    stretch[f] = rotation[f].transpose() * map;
  }
  const FaceRotations rotations(topology, rotation);

  // The edge Laplacian, fixed vertices eliminated: free vertex v is unknown index[v].
  auto is_fixed = [&fixed](int v) { return !fixed.empty() && fixed[v]; };
  std::vector<int> index(n, -1);
  int num_free = 0;
  for (int v = 0; v < n; ++v)
    if (!is_fixed(v)) index[v] = num_free++;
  std::vector<Eigen::Triplet<double>> triplets;
  std::vector<double> diagonal(num_free, 0.0);
  auto edge_weight = [&a](int i, int j) { return 1.0 / (a.row(j) - a.row(i)).squaredNorm(); };
  for (int f = 0; f < num_faces; ++f)
    for (int c = 0; c < 3; ++c) {
      const int i = topology.faces(f, c), j = topology.faces(f, (c + 1) % 3);
      const double weight = edge_weight(i, j);
      if (index[i] >= 0) diagonal[index[i]] += weight;
      if (index[j] >= 0) diagonal[index[j]] += weight;
      if (index[i] >= 0 && index[j] >= 0)
        triplets.emplace_back(std::min(index[i], index[j]), std::max(index[i], index[j]), -weight);
    }
  double mean_diagonal = 0.0;
  for (double d : diagonal) mean_diagonal += d;
  const double regularization = num_free > 0 ? kTranslationWeight * mean_diagonal / num_free : 0.0;
  for (int v = 0; v < num_free; ++v) triplets.emplace_back(v, v, diagonal[v] + regularization);
  Eigen::SparseMatrix<double> upper(num_free, num_free);
  upper.setFromTriplets(triplets.begin(), triplets.end());
  upper.makeCompressed();
  internal::SupernodalCholesky cholesky;
  if (num_free > 0) {
    const cholmod_sparse view = internal::SymmetricView(upper, internal::StoredTriangle::kUpper);
    if (!cholesky.Analyze(view) || !cholesky.Factorize(view))
      throw Error("rigid blend: the edge Laplacian does not factorize");
  }

  Path path(num_steps + 1);
  path.front() = a;
  path.back() = b;
  std::vector<Eigen::Matrix3d> map(num_faces);
  for (int k = 1; k < num_steps; ++k) {
    const double t = double(k) / num_steps;
    const Positions linear = Blend(a, b, t);
    const std::vector<Eigen::Matrix3d> rotation_at = rotations.At(t);
    for (int f = 0; f < num_faces; ++f)
      map[f] = rotation_at[f] * ((1.0 - t) * Eigen::Matrix3d::Identity() + t * stretch[f]);
    // Normal equations of sum_edges weight |x_j - x_i - F_f(t) (a_j - a_i)|^2; the
    // translation pin is added below.
    Eigen::MatrixXd edges = Eigen::MatrixXd::Zero(num_free, 3);
    for (int f = 0; f < num_faces; ++f)
      for (int c = 0; c < 3; ++c) {
        const int i = topology.faces(f, c), j = topology.faces(f, (c + 1) % 3);
        const double weight = edge_weight(i, j);
        const Eigen::RowVector3d target = (map[f] * (a.row(j) - a.row(i)).transpose()).transpose();
        if (index[j] >= 0) {
          edges.row(index[j]) += weight * target;
          if (index[i] < 0) edges.row(index[j]) += weight * linear.row(i);
        }
        if (index[i] >= 0) {
          edges.row(index[i]) -= weight * target;
          if (index[j] < 0) edges.row(index[i]) += weight * linear.row(j);
        }
      }
    // (L + r I) x = b + r y with y the last solution, from the linear blend: each
    // solve keeps the components' centroids (L's columns and b sum to zero), and the
    // pin's pull towards y shrinks by about r / (L's smallest non-zero eigenvalue) per
    // solve, so a few give the fit itself.
    Eigen::MatrixXd x = Eigen::MatrixXd::Zero(num_free, 3);
    for (int v = 0; v < n; ++v)
      if (index[v] >= 0) x.row(index[v]) = linear.row(v);
    for (int solve = 0; solve < kTranslationSolves && num_free > 0; ++solve) {
      x = edges + regularization * x;
      cholesky.SolveColumns(x.data(), 3);
    }
    Positions& shape = path[k];
    shape = linear;
    for (int v = 0; v < n; ++v)
      if (index[v] >= 0) shape.row(v) = x.row(index[v]);
    // The pin leaves the centroids to rounding amplified by 1 / r: they are set exactly
    // where no fixed vertex holds a component.
    Eigen::MatrixXd shift = Eigen::MatrixXd::Zero(topology.num_components, 3);
    std::vector<int> count(topology.num_components, 0);
    std::vector<bool> held(topology.num_components, false);
    for (int v = 0; v < n; ++v) {
      const int c = topology.vertex_component[v];
      shift.row(c) += linear.row(v) - shape.row(v);
      ++count[c];
      if (index[v] < 0) held[c] = true;
    }
    for (int v = 0; v < n; ++v) {
      const int c = topology.vertex_component[v];
      if (!held[c]) shape.row(v) += shift.row(c) / count[c];
    }
    if (!shape.allFinite()) throw Error("rigid blend: the fit of the edges failed (out of memory?)");
  }
  return path;
}

double LinearBlendAreaRatio(const Topology& topology, const Positions& a, const Positions& b, int num_steps) {
  double ratio = 1.0;
  std::vector<double> smaller(topology.num_faces());
  for (int f = 0; f < topology.num_faces(); ++f)
    smaller[f] = std::min(internal::TriangleArea(topology, a, f), internal::TriangleArea(topology, b, f));
  for (int k = 1; k < num_steps; ++k) {
    const Positions blend = Blend(a, b, double(k) / num_steps);
    for (int f = 0; f < topology.num_faces(); ++f)
      if (smaller[f] > 0.0) ratio = std::min(ratio, internal::TriangleArea(topology, blend, f) / smaller[f]);
  }
  return ratio;
}

}  // namespace shellspace
