#include "multires/simultaneous_decimation.h"

#include <CGAL/Simple_cartesian.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/Surface_mesh_simplification/Edge_collapse_visitor_base.h>
#include <CGAL/Surface_mesh_simplification/edge_collapse.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "multires/level_restriction.h"

namespace shellspace {
namespace {

namespace SMS = CGAL::Surface_mesh_simplification;
using Kernel = CGAL::Simple_cartesian<double>;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
using VertexIndex = Mesh::Vertex_index;
using Vector3 = Eigen::Vector3d;

// A symmetric 4 x 4 quadric [A b; b^T c], upper triangle row by row.
using Quadric = std::array<double, 10>;

// weight * (n . x + d)^2 as a quadric.
void AddPlane(const Vector3& n, double d, double weight, Quadric* q) {
  const double p[4] = {n.x(), n.y(), n.z(), d};
  int k = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j) (*q)[k++] += weight * p[i] * p[j];
}

double Evaluate(const Quadric& q, const Vector3& x) {
  const double p[4] = {x.x(), x.y(), x.z(), 1.0};
  double sum = 0;
  int k = 0;
  for (int i = 0; i < 4; ++i)
    for (int j = i; j < 4; ++j) sum += (i == j ? 1.0 : 2.0) * q[k++] * p[i] * p[j];
  return sum;
}

// The removal the policies agree on for one edge: `removed` goes into `kept`.
struct Collapse {
  VertexIndex kept, removed;
  double cost = 0;
  bool allowed = false;
};

// Everything the cost, placement, filter, stop and visitor policies share, indexed by
// the input level's vertex (the fine index); `fine_index` maps CGAL's vertices to it.
class Decimation {
 public:
  Decimation(const MeshLevel& fine, const DecimationOptions& options, const Mesh& mesh)
      : fine_(fine),
        mesh_(mesh),
        options_(options),
        cos_max_deviation_(std::cos(options.max_normal_deviation_degrees * M_PI / 180.0)),
        num_vertices_(fine.topology.num_vertices) {
    const int n = fine.topology.num_vertices;
    fine_index_.resize(n);
    for (int v = 0; v < n; ++v) fine_index_[v] = v;
    quadrics_.assign(fine.shapes.size(), std::vector<Quadric>(n, Quadric{}));
    normals_.assign(fine.shapes.size(), std::vector<Vector3>(n, Vector3::Zero()));
    tie_weight_.assign(fine.shapes.size(), 0.0);
    const Topology& t = fine.topology;
    std::vector<std::array<int, 2>> boundary(t.boundary_edges.begin(), t.boundary_edges.end());
    std::sort(boundary.begin(), boundary.end());
    boundary_.assign(n, false);
    for (const auto& [u, v] : boundary) boundary_[u] = boundary_[v] = true;
    for (size_t s = 0; s < fine.shapes.size(); ++s) {
      const Positions& x = fine.shapes[s];
      for (int f = 0; f < t.num_faces(); ++f) {
        const Vector3 a = x.row(t.faces(f, 0)), b = x.row(t.faces(f, 1)), c = x.row(t.faces(f, 2));
        const Vector3 cross = (b - a).cross(c - a);
        const double area = 0.5 * cross.norm();
        for (int k = 0; k < 3; ++k) normals_[s][t.faces(f, k)] += cross;
        if (!(area > 0)) continue;
        const Vector3 n_f = cross.normalized();
        for (int k = 0; k < 3; ++k) AddPlane(n_f, -n_f.dot(a), area, &quadrics_[s][t.faces(f, k)]);
      }
      // Each boundary edge holds its endpoints to the plane through it perpendicular to
      // its face, so that the boundary keeps its shape and corners.
      for (int f = 0; f < t.num_faces(); ++f) {
        for (int c = 0; c < 3; ++c) {
          const int u = t.faces(f, c), v = t.faces(f, (c + 1) % 3);
          if (!std::binary_search(boundary.begin(), boundary.end(), std::array<int, 2>{u, v})) continue;
          const Vector3 a = x.row(t.faces(f, 0)), b = x.row(t.faces(f, 1)), d = x.row(t.faces(f, 2));
          const Vector3 xu = x.row(u), xv = x.row(v);
          const Vector3 m = (xv - xu).cross((b - a).cross(d - a));
          if (!(m.norm() > 0)) continue;
          const Vector3 m_unit = m.normalized();
          const double weight = (xv - xu).squaredNorm();
          AddPlane(m_unit, -m_unit.dot(xu), weight, &quadrics_[s][u]);
          AddPlane(m_unit, -m_unit.dot(xu), weight, &quadrics_[s][v]);
        }
      }
      for (Vector3& normal : normals_[s]) normal = normal.norm() > 0 ? Vector3(normal.normalized()) : Vector3::Zero();
      double squared_edges = 0;
      for (const auto& [u, v] : t.edges) squared_edges += (x.row(u) - x.row(v)).squaredNorm();
      tie_weight_[s] = 1e-6 * squared_edges / static_cast<double>(t.edges.size());
    }
  }

  // The collapse of the profile's edge the rules allow at the lower cost. CGAL asks
  // for the placement, the cost, the filter and the visitor of one edge in a row with
  // nothing collapsed in between: the last answer is kept for them.
  template <class Profile>
  Collapse Choose(const Profile& profile) const {
    if (cached_edge_ == profile.v0_v1() && cached_generation_ == generation_) return cached_;
    cached_ = ChooseUncached(profile);
    cached_edge_ = profile.v0_v1();
    cached_generation_ = generation_;
    return cached_;
  }

  template <class Profile>
  Collapse ChooseUncached(const Profile& profile) const {
    const bool border_edge = profile.is_v0_v1_a_border() || profile.is_v1_v0_a_border();
    Collapse best;
    for (const auto& [removed, kept] : {std::pair{profile.v0(), profile.v1()}, std::pair{profile.v1(), profile.v0()}}) {
      const int r = FineIndex(removed), k = FineIndex(kept);
      if (boundary_[r] && !border_edge) continue;
      if (fine_.fixed.IsFixed(r) != fine_.fixed.IsFixed(k)) continue;
      double cost = 0;
      for (size_t s = 0; s < quadrics_.size(); ++s) {
        const Vector3 x_k = fine_.shapes[s].row(k);
        const Vector3 x_r = fine_.shapes[s].row(r);
        cost += Evaluate(quadrics_[s][r], x_k) + Evaluate(quadrics_[s][k], x_k) +
                tie_weight_[s] * (x_k - x_r).squaredNorm();
      }
      if (!best.allowed || cost < best.cost || (cost == best.cost && r > FineIndex(best.removed)))
        best = {kept, removed, cost, true};
    }
    return best;
  }

  // Whether every triangle the collapse creates passes the quality and normal tests
  // in every shape.
  bool Acceptable(const Collapse& c) const {
    const int k = FineIndex(c.kept);
    for (auto h : CGAL::halfedges_around_target(c.removed, mesh_)) {
      if (mesh_.is_border(h)) continue;
      const VertexIndex next = mesh_.target(mesh_.next(h)), previous = mesh_.source(h);
      if (next == c.kept || previous == c.kept) continue;  // the triangles that disappear
      const int corners[3] = {k, FineIndex(next), FineIndex(previous)};
      for (size_t s = 0; s < fine_.shapes.size(); ++s) {
        const Positions& x = fine_.shapes[s];
        const Vector3 a = x.row(corners[0]), b = x.row(corners[1]), d = x.row(corners[2]);
        const Vector3 cross = (b - a).cross(d - a);
        const double sum_squares = (b - a).squaredNorm() + (d - b).squaredNorm() + (a - d).squaredNorm();
        const double twice_area = cross.norm();
        if (!(twice_area > 0) || 2 * std::sqrt(3.0) * twice_area < options_.min_triangle_quality * sum_squares)
          return false;
        const Vector3 unit = cross / twice_area;
        for (int corner : corners)
          if (unit.dot(normals_[s][corner]) < cos_max_deviation_) return false;
      }
    }
    return true;
  }

  void Collapsed(const Collapse& c, VertexIndex result) {
    const int k = FineIndex(c.kept), r = FineIndex(c.removed);
    for (auto& quadrics : quadrics_)
      for (int i = 0; i < 10; ++i) quadrics[k][i] += quadrics[r][i];
    fine_index_[result] = k;
    --num_vertices_;
    ++generation_;
  }

  int FineIndex(VertexIndex v) const { return fine_index_[v]; }
  bool Done() const { return num_vertices_ <= options_.target_vertices; }
  Point PointOf(VertexIndex v) const { return mesh_.point(v); }

 private:
  const MeshLevel& fine_;
  const Mesh& mesh_;
  DecimationOptions options_;
  double cos_max_deviation_;
  int num_vertices_;
  std::vector<int> fine_index_;
  std::vector<std::vector<Quadric>> quadrics_;
  std::vector<std::vector<Vector3>> normals_;
  std::vector<double> tie_weight_;
  // Boundary vertices stay on the boundary and interior ones inside (the rules let no
  // collapse change that), so the input's flags hold throughout.
  std::vector<bool> boundary_;
  long generation_ = 0;  // collapses so far
  mutable Mesh::Halfedge_index cached_edge_;
  mutable long cached_generation_ = -1;
  mutable Collapse cached_;
};

struct Cost {
  const Decimation* d;
  template <class Profile>
  boost::optional<double> operator()(const Profile& profile, const boost::optional<Point>& placement) const {
    if (!placement) return boost::none;
    const Collapse c = d->Choose(profile);
    return c.allowed ? boost::optional<double>(c.cost) : boost::none;
  }
};

// The kept vertex stays where it is.
struct Placement {
  const Decimation* d;
  template <class Profile>
  boost::optional<Point> operator()(const Profile& profile) const {
    const Collapse c = d->Choose(profile);
    return c.allowed ? boost::optional<Point>(d->PointOf(c.kept)) : boost::none;
  }
};

struct Filter {
  const Decimation* d;
  template <class Profile>
  boost::optional<Point> operator()(const Profile& profile, boost::optional<Point> placement) const {
    if (!placement) return placement;
    const Collapse c = d->Choose(profile);
    return c.allowed && d->Acceptable(c) ? placement : boost::none;
  }
};

struct Stop {
  const Decimation* d;
  template <class Profile>
  bool operator()(const double&, const Profile&, std::size_t, std::size_t) const {
    return d->Done();
  }
};

struct Visitor : SMS::Edge_collapse_visitor_base<Mesh> {
  Decimation* d;
  Collapse* pending;
  void OnCollapsing(const Profile& profile, const boost::optional<Point>&) { *pending = d->Choose(profile); }
  void OnCollapsed(const Profile&, const vertex_descriptor& result) { d->Collapsed(*pending, result); }
};

}  // namespace

MeshLevel DecimateLevel(const MeshLevel& fine, const DecimationOptions& options) {
  if (fine.shapes.empty()) throw Error("decimation: no shapes given");
  const Topology& t = fine.topology;
  Mesh mesh;
  mesh.reserve(t.num_vertices, t.edges.size(), t.num_faces());
  for (int v = 0; v < t.num_vertices; ++v) {
    const auto& x = fine.shapes[0].row(v);
    mesh.add_vertex(Point(x(0), x(1), x(2)));
  }
  for (int f = 0; f < t.num_faces(); ++f) {
    const auto face = mesh.add_face(VertexIndex(t.faces(f, 0)), VertexIndex(t.faces(f, 1)), VertexIndex(t.faces(f, 2)));
    if (face == Mesh::null_face()) throw Error("decimation: face " + std::to_string(f) + " is not manifold");
  }
  Decimation decimation(fine, options, mesh);
  Collapse pending;
  Visitor visitor;
  visitor.d = &decimation;
  visitor.pending = &pending;
  SMS::edge_collapse(mesh, Stop{&decimation},
                     CGAL::parameters::get_cost(Cost{&decimation})
                         .get_placement(Placement{&decimation})
                         .filter(Filter{&decimation})
                         .visitor(visitor));

  std::vector<int> fine_vertex;
  for (VertexIndex v : mesh.vertices()) fine_vertex.push_back(decimation.FineIndex(v));
  std::sort(fine_vertex.begin(), fine_vertex.end());
  std::vector<int> coarse_index(t.num_vertices, -1);
  for (size_t i = 0; i < fine_vertex.size(); ++i) coarse_index[fine_vertex[i]] = static_cast<int>(i);
  Faces faces(mesh.number_of_faces(), 3);
  int row = 0;
  for (auto f : mesh.faces()) {
    int c = 0;
    for (VertexIndex v : CGAL::vertices_around_face(mesh.halfedge(f), mesh))
      faces(row, c++) = coarse_index[decimation.FineIndex(v)];
    ++row;
  }
  return RestrictLevel(fine, std::move(fine_vertex), faces);
}

}  // namespace shellspace
