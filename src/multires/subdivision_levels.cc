#include "multires/subdivision_levels.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <map>
#include <utility>
#include <vector>

#include "multires/level_restriction.h"

namespace shellspace {
namespace {

constexpr int kCentre = 3;  // face type of a centre face; 0, 1, 2: corner at that local vertex

// A face as an oriented triangle, rotated so that its smallest vertex comes first.
struct OrientedTriangle {
  std::array<int, 3> v;
  int face;
  bool operator<(const OrientedTriangle& o) const { return v < o.v; }
};

OrientedTriangle Canonical(int a, int b, int c, int face) {
  if (b < a && b < c) return {{b, c, a}, face};
  if (c < a && c < b) return {{c, a, b}, face};
  return {{a, b, c}, face};
}

// Fine-mesh adjacency shared by all hypotheses.
struct FineMesh {
  const Faces& faces;
  std::vector<int> face_offsets, vertex_faces;  // faces around each vertex (CSR)
  std::vector<int> neighbour;                   // 3 f + j: face across edge (f[j], f[j+1]), or -1
  std::vector<OrientedTriangle> sorted;         // for lookup by vertices

  FineMesh(const Topology& topology) : faces(topology.faces) {
    const int n = topology.num_vertices, nf = topology.num_faces();
    face_offsets.assign(n + 1, 0);
    for (int f = 0; f < nf; ++f)
      for (int c = 0; c < 3; ++c) ++face_offsets[faces(f, c) + 1];
    for (int v = 0; v < n; ++v) face_offsets[v + 1] += face_offsets[v];
    vertex_faces.resize(face_offsets[n]);
    std::vector<int> fill(face_offsets.begin(), face_offsets.end() - 1);
    for (int f = 0; f < nf; ++f)
      for (int c = 0; c < 3; ++c) vertex_faces[fill[faces(f, c)]++] = f;
    neighbour.assign(3 * static_cast<size_t>(nf), -1);
    for (int f = 0; f < nf; ++f) {
      for (int j = 0; j < 3; ++j) {
        const int u = faces(f, j), v = faces(f, (j + 1) % 3);
        for (int k = face_offsets[u]; k < face_offsets[u + 1]; ++k) {
          const int g = vertex_faces[k];
          if (g != f && LocalIndex(g, v) >= 0) neighbour[3 * f + j] = g;
        }
      }
    }
    sorted.reserve(nf);
    for (int f = 0; f < nf; ++f) sorted.push_back(Canonical(faces(f, 0), faces(f, 1), faces(f, 2), f));
    std::sort(sorted.begin(), sorted.end());
  }

  int LocalIndex(int f, int v) const {
    for (int c = 0; c < 3; ++c)
      if (faces(f, c) == v) return c;
    return -1;
  }

  // The face with oriented vertices (a, b, c), or -1.
  int Find(int a, int b, int c) const {
    const OrientedTriangle key = Canonical(a, b, c, -1);
    auto it = std::lower_bound(sorted.begin(), sorted.end(), key);
    return it != sorted.end() && it->v == key.v ? it->face : -1;
  }
};

// What one accepted hypothesis makes of a component.
struct ComponentCoarsening {
  std::vector<int> coarse_vertices;  // sorted fine indices
  // Per coarse face: the key (its lowest child index) and its vertices, rotated.
  std::vector<std::pair<int, std::array<int, 3>>> faces;
};

// Whether x_m is the midpoint of x_u and x_w in every shape, to the tolerance in the header.
bool IsMidpoint(const std::vector<Positions>& shapes, int m, int u, int w) {
  constexpr double kRelative = 1e-9;
  const double rounding = 8 * std::numeric_limits<double>::epsilon();
  for (const Positions& x : shapes) {
    const double deviation = (x.row(m) - 0.5 * (x.row(u) + x.row(w))).lpNorm<Eigen::Infinity>();
    const double scale = std::max(x.row(u).lpNorm<Eigen::Infinity>(), x.row(w).lpNorm<Eigen::Infinity>());
    if (!(deviation <= kRelative * (x.row(u) - x.row(w)).norm() + rounding * scale)) return false;
  }
  return true;
}

class ComponentSolver {
 public:
  ComponentSolver(const FineMesh& mesh, const std::vector<Positions>& shapes, int num_vertices)
      : mesh_(mesh),
        shapes_(shapes),
        type_(mesh.faces.rows(), -1),
        claimed_(mesh.faces.rows(), false),
        role_(num_vertices, -1),
        ends_(num_vertices, {-1, -1}) {}

  // The coarsening of the component made of `faces` (ascending) under the hypothesis
  // that its first face has type `seed_type`, or false.
  bool Try(const std::vector<int>& faces, int seed_type, ComponentCoarsening* out) {
    Reset(faces);
    return Propagate(faces, seed_type) && AssignRoles(faces) && FindEdges(faces) && BuildFaces(faces, out);
  }

 private:
  void Reset(const std::vector<int>& faces) {
    for (int f : faces) {
      type_[f] = -1;
      claimed_[f] = false;
      for (int c = 0; c < 3; ++c) {
        role_[mesh_.faces(f, c)] = -1;
        ends_[mesh_.faces(f, c)] = {-1, -1};
      }
    }
  }

  // Labels every face from the seed's type: across an edge of a centre face lies a
  // corner face whose coarse vertex is the one off the edge; across the new-new edge of
  // a corner face its centre face; across its other edges corner faces of the same
  // coarse vertex.
  bool Propagate(const std::vector<int>& faces, int seed_type) {
    std::vector<int> queue{faces.front()};
    type_[faces.front()] = seed_type;
    for (size_t q = 0; q < queue.size(); ++q) {
      const int f = queue[q], t = type_[f];
      for (int j = 0; j < 3; ++j) {
        const int g = mesh_.neighbour[3 * f + j];
        if (g < 0) continue;
        const int u = mesh_.faces(f, j), v = mesh_.faces(f, (j + 1) % 3);
        int required;
        if (t == kCentre) {
          required = 3 - mesh_.LocalIndex(g, u) - mesh_.LocalIndex(g, v);
        } else if (t == (j + 2) % 3) {
          required = kCentre;
        } else {
          required = mesh_.LocalIndex(g, mesh_.faces(f, t));
        }
        if (type_[g] < 0) {
          type_[g] = required;
          queue.push_back(g);
        } else if (type_[g] != required) {
          return false;
        }
      }
    }
    return queue.size() == faces.size();
  }

  // role 0: coarse vertex, 1: new vertex; one role per vertex.
  bool AssignRoles(const std::vector<int>& faces) {
    for (int f : faces) {
      for (int c = 0; c < 3; ++c) {
        const int role = type_[f] == c ? 0 : 1;
        int& r = role_[mesh_.faces(f, c)];
        if (r >= 0 && r != role) return false;
        r = role;
      }
    }
    return true;
  }

  // Each new vertex's coarse edge: its two coarse neighbours, at whose midpoint it lies.
  bool FindEdges(const std::vector<int>& faces) {
    for (int f : faces) {
      for (int c = 0; c < 3; ++c) {
        const int m = mesh_.faces(f, c);
        if (role_[m] != 1 || ends_[m][0] >= 0) continue;
        std::vector<int> coarse;
        for (int k = mesh_.face_offsets[m]; k < mesh_.face_offsets[m + 1]; ++k) {
          const int g = mesh_.vertex_faces[k];
          for (int d = 0; d < 3; ++d)
            if (role_[mesh_.faces(g, d)] == 0) coarse.push_back(mesh_.faces(g, d));
        }
        std::sort(coarse.begin(), coarse.end());
        coarse.erase(std::unique(coarse.begin(), coarse.end()), coarse.end());
        if (coarse.size() != 2 || !IsMidpoint(shapes_, m, coarse[0], coarse[1])) return false;
        ends_[m] = {coarse[0], coarse[1]};
      }
    }
    return true;
  }

  // The coarse vertex shared by the edges of new vertices m and p, or -1.
  int Shared(int m, int p) const {
    const auto& a = ends_[m];
    const auto& b = ends_[p];
    if (a == b) return -1;
    if (a[0] == b[0] || a[0] == b[1]) return a[0];
    if (a[1] == b[0] || a[1] == b[1]) return a[1];
    return -1;
  }

  // A coarse face per centre face (x, y, z) = (m_ab, m_bc, m_ca); the component passes
  // if its faces are exactly these coarse faces' children, each claimed once, and no
  // coarse edge has two new vertices.
  bool BuildFaces(const std::vector<int>& faces, ComponentCoarsening* out) {
    std::map<std::array<int, 2>, int> edge_vertex;
    ComponentCoarsening result;
    size_t claimed = 0;
    for (int g : faces) {
      if (type_[g] != kCentre) continue;
      const int x = mesh_.faces(g, 0), y = mesh_.faces(g, 1), z = mesh_.faces(g, 2);
      const int a = Shared(z, x), b = Shared(x, y), c = Shared(y, z);
      if (a < 0 || b < 0 || c < 0 || a == b || b == c || c == a) return false;
      for (int m : {x, y, z}) {
        auto [it, inserted] = edge_vertex.emplace(ends_[m], m);
        if (!inserted && it->second != m) return false;
      }
      const std::array<int, 3> corner_children{mesh_.Find(a, x, z), mesh_.Find(x, b, y), mesh_.Find(z, y, c)};
      int lowest_corner = 0;
      for (int k = 0; k < 3; ++k) {
        const int child = corner_children[k];
        if (child < 0 || claimed_[child]) return false;
        claimed_[child] = true;
        if (child < corner_children[lowest_corner]) lowest_corner = k;
      }
      claimed_[g] = true;
      claimed += 4;
      const std::array<int, 3> abc{a, b, c};
      const int key = std::min(g, *std::min_element(corner_children.begin(), corner_children.end()));
      result.faces.push_back({key, {abc[lowest_corner], abc[(lowest_corner + 1) % 3], abc[(lowest_corner + 2) % 3]}});
    }
    if (claimed != faces.size()) return false;
    for (int f : faces)
      for (int c = 0; c < 3; ++c)
        if (role_[mesh_.faces(f, c)] == 0) result.coarse_vertices.push_back(mesh_.faces(f, c));
    std::sort(result.coarse_vertices.begin(), result.coarse_vertices.end());
    result.coarse_vertices.erase(std::unique(result.coarse_vertices.begin(), result.coarse_vertices.end()),
                                 result.coarse_vertices.end());
    *out = std::move(result);
    return true;
  }

  const FineMesh& mesh_;
  const std::vector<Positions>& shapes_;
  std::vector<int> type_;
  std::vector<bool> claimed_;
  std::vector<int> role_;
  std::vector<std::array<int, 2>> ends_;
};

}  // namespace

std::optional<MeshLevel> CoarsenSubdivision(const MeshLevel& fine) {
  const Topology& topology = fine.topology;
  const int nf = topology.num_faces();
  if (nf == 0 || nf % 4 != 0) return std::nullopt;
  const FineMesh mesh(topology);
  std::vector<std::vector<int>> component_faces(topology.num_components);
  for (int f = 0; f < nf; ++f) component_faces[topology.vertex_component[topology.faces(f, 0)]].push_back(f);

  ComponentSolver solver(mesh, fine.shapes, topology.num_vertices);
  std::vector<int> coarse_vertices;
  std::vector<std::pair<int, std::array<int, 3>>> coarse_faces;
  for (const std::vector<int>& faces : component_faces) {
    std::optional<ComponentCoarsening> best;
    for (int seed_type = 0; seed_type < 4; ++seed_type) {
      ComponentCoarsening candidate;
      if (solver.Try(faces, seed_type, &candidate) && (!best || candidate.coarse_vertices < best->coarse_vertices))
        best = std::move(candidate);
    }
    if (!best) return std::nullopt;
    coarse_vertices.insert(coarse_vertices.end(), best->coarse_vertices.begin(), best->coarse_vertices.end());
    coarse_faces.insert(coarse_faces.end(), best->faces.begin(), best->faces.end());
  }
  std::sort(coarse_vertices.begin(), coarse_vertices.end());
  std::sort(coarse_faces.begin(), coarse_faces.end());

  std::vector<int> coarse_index(topology.num_vertices, -1);
  for (size_t i = 0; i < coarse_vertices.size(); ++i) coarse_index[coarse_vertices[i]] = static_cast<int>(i);
  Faces faces(coarse_faces.size(), 3);
  for (size_t f = 0; f < coarse_faces.size(); ++f)
    for (int c = 0; c < 3; ++c) faces(f, c) = coarse_index[coarse_faces[f].second[c]];
  // The checks above leave FromFaces nothing to reject; a mesh it did reject would not
  // be a subdivision of a valid mesh.
  try {
    MeshLevel coarse = RestrictLevel(fine, std::move(coarse_vertices), faces);
    coarse.from_subdivision = true;
    return coarse;
  } catch (const Error&) {
    return std::nullopt;
  }
}

}  // namespace shellspace
