#include "shellspace/gauge.h"

#include <limits>
#include <string>

#include <Eigen/Geometry>

namespace shellspace {
namespace {

using Eigen::Vector3d;

Vector3d Point(const Positions& shape, int v) { return shape.row(v).transpose(); }

double DistanceToLine(const Vector3d& p, const Vector3d& a, const Vector3d& direction) {
  const Vector3d d = p - a;
  return (d - d.dot(direction) * direction).norm();
}

// The vertex of `candidates` maximizing `score` among those `eligible`, or -1.
template <typename Eligible, typename Score>
int ArgMax(const std::vector<int>& candidates, Eligible eligible, Score score) {
  int best = -1;
  double best_score = -std::numeric_limits<double>::infinity();
  for (int v : candidates) {
    if (!eligible(v)) continue;
    const double s = score(v);
    if (s > best_score) best = v, best_score = s;
  }
  return best;
}

// An orthonormal basis whose first column is `first` and whose first two columns span
// the plane of `first` and `second` (if given).
Eigen::Matrix3d Frame(const Vector3d& first, const Vector3d& second) {
  Eigen::Matrix3d basis;
  basis.col(0) = first.normalized();
  Vector3d u = second - second.dot(basis.col(0)) * basis.col(0);
  if (u.norm() < 1e-300) u = basis.col(0).unitOrthogonal();
  basis.col(1) = u.normalized();
  basis.col(2) = basis.col(0).cross(basis.col(1));
  return basis;
}

struct Component {
  std::vector<int> fixed, free;
  double size = 0.0;  // bounding-box diagonal
  Vector3d centroid = Vector3d::Zero();
};

std::vector<Component> Components(const Topology& topology, const Positions& shape, const std::vector<bool>& fixed) {
  std::vector<Component> components(topology.num_components);
  std::vector<Eigen::AlignedBox3d> boxes(topology.num_components);
  for (int v = 0; v < topology.num_vertices; ++v) {
    Component& c = components[topology.vertex_component[v]];
    (fixed.empty() || !fixed[v] ? c.free : c.fixed).push_back(v);
    c.centroid += Point(shape, v);
    boxes[topology.vertex_component[v]].extend(Point(shape, v));
  }
  for (int i = 0; i < topology.num_components; ++i) {
    Component& c = components[i];
    c.centroid /= static_cast<double>(c.fixed.size() + c.free.size());
    c.size = boxes[i].diagonal().norm();
  }
  return components;
}

// Pins the gauge of one component; returns its (A, B, C), -1 where not needed.
std::array<int, 3> PinComponent(const Component& c, const Positions& shape, int index, VertexDofs* dofs) {
  const double tolerance = 1e-9 * c.size;
  auto fail = [index]() {
    throw Error("gauge: component " + std::to_string(index) +
                " has all its free vertices on one line; cannot remove its rotations");
  };
  std::array<int, 3> abc = {-1, -1, -1};
  int a = -1, b = -1;
  if (c.fixed.empty()) {
    a = ArgMax(c.free, [](int) { return true; }, [&](int v) { return -(Point(shape, v) - c.centroid).norm(); });
    dofs->dims[a] = 0;
    abc[0] = a;
  } else {
    a = c.fixed.front();
    b = ArgMax(c.fixed, [](int) { return true; }, [&](int v) { return (Point(shape, v) - Point(shape, a)).norm(); });
    if ((Point(shape, b) - Point(shape, a)).norm() <= tolerance) b = -1;
  }
  const Vector3d pa = Point(shape, a);
  if (b < 0) {
    // Only A is pinned: B slides along the line AB.
    b = ArgMax(c.free, [a](int v) { return v != a; }, [&](int v) { return (Point(shape, v) - pa).norm(); });
    if (b < 0 || (Point(shape, b) - pa).norm() <= tolerance) fail();
    dofs->dims[b] = 1;
    dofs->basis[b] = Frame(Point(shape, b) - pa, Vector3d::Zero());
    abc[1] = b;
  } else {
    // The fixed vertices span a plane already: no rotation is left.
    const Vector3d direction = (Point(shape, b) - pa).normalized();
    const int off_line = ArgMax(c.fixed, [](int) { return true; },
                                [&](int v) { return DistanceToLine(Point(shape, v), pa, direction); });
    if (DistanceToLine(Point(shape, off_line), pa, direction) > tolerance) return abc;
  }
  // C moves in the plane of A, B and C: the rotation about AB is gone.
  const Vector3d direction = (Point(shape, b) - pa).normalized();
  const int cv = ArgMax(c.free, [dofs](int v) { return dofs->dims[v] == 3; },
                        [&](int v) { return DistanceToLine(Point(shape, v), pa, direction); });
  if (cv < 0 || DistanceToLine(Point(shape, cv), pa, direction) <= tolerance) fail();
  dofs->dims[cv] = 2;
  dofs->basis[cv] = Frame(direction, Point(shape, cv) - pa);
  abc[2] = cv;
  return abc;
}

}  // namespace

VertexDofs ChooseVertexDofs(const Topology& topology, const Positions& shape, const std::vector<bool>& fixed,
                            bool remove_gauge) {
  if (shape.rows() != topology.num_vertices) throw Error("gauge: shape and topology differ in vertex count");
  if (!shape.allFinite()) throw Error("gauge: the shape has non-finite coordinates");
  if (!fixed.empty() && static_cast<int>(fixed.size()) != topology.num_vertices)
    throw Error("gauge: the fixed-vertex mask has " + std::to_string(fixed.size()) + " entries for " +
                std::to_string(topology.num_vertices) + " vertices");
  VertexDofs dofs;
  dofs.dims.assign(topology.num_vertices, 3);
  dofs.basis.assign(topology.num_vertices, Eigen::Matrix3d::Identity());
  for (int v = 0; v < topology.num_vertices; ++v)
    if (!fixed.empty() && fixed[v]) dofs.dims[v] = 0;
  if (remove_gauge) {
    const std::vector<Component> components = Components(topology, shape, fixed);
    for (int i = 0; i < topology.num_components; ++i)
      dofs.gauge_vertices.push_back(PinComponent(components[i], shape, i, &dofs));
  }
  dofs.offset.resize(topology.num_vertices);
  for (int v = 0; v < topology.num_vertices; ++v) {
    dofs.offset[v] = dofs.num_dofs;
    dofs.num_dofs += dofs.dims[v];
  }
  return dofs;
}

SubspaceManifold::SubspaceManifold(const Eigen::Matrix3d& basis, int dims) : basis_(basis), dims_(dims) {
  if (dims < 1 || dims > 2) throw Error("SubspaceManifold: dims must be 1 or 2");
}

bool SubspaceManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  Eigen::Map<Vector3d> out(x_plus_delta);
  out = Eigen::Map<const Vector3d>(x) + basis_.leftCols(dims_) * Eigen::Map<const Eigen::VectorXd>(delta, dims_);
  return true;
}

bool SubspaceManifold::PlusJacobian(const double*, double* jacobian) const {
  // Row-major 3 x dims.
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobian, 3, dims_) =
      basis_.leftCols(dims_);
  return true;
}

bool SubspaceManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Eigen::VectorXd>(y_minus_x, dims_) =
      basis_.leftCols(dims_).transpose() * (Eigen::Map<const Vector3d>(y) - Eigen::Map<const Vector3d>(x));
  return true;
}

bool SubspaceManifold::MinusJacobian(const double*, double* jacobian) const {
  // Row-major dims x 3.
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(jacobian, dims_, 3) =
      basis_.leftCols(dims_).transpose();
  return true;
}

void ApplyVertexDofs(const VertexDofs& dofs, double* shape, ceres::Problem* problem) {
  for (size_t v = 0; v < dofs.dims.size(); ++v) {
    double* block = shape + 3 * v;
    if (!problem->HasParameterBlock(block)) continue;
    if (dofs.dims[v] == 0) {
      problem->SetParameterBlockConstant(block);
    } else if (dofs.dims[v] < 3) {
      problem->SetManifold(block, new SubspaceManifold(dofs.basis[v], dofs.dims[v]));
    }
  }
}

}  // namespace shellspace
