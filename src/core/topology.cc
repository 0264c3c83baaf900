// shellspace/topology.cc
//
// Topology from a face list in O(n log n): the 3n half-edges are sorted by their
// undirected edge, so each edge's half-edges are adjacent; union-find over corners
// (a face at one of its vertices) then counts the fans around every vertex, and
// union-find over faces gives the connected components.
#include "shellspace/topology.h"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>
#include <utility>

namespace shellspace {
namespace {

std::string EdgeName(int a, int b) { return "(" + std::to_string(a) + ", " + std::to_string(b) + ")"; }

// Disjoint sets with path halving and union by size.
class UnionFind {
 public:
  explicit UnionFind(int n) : parent_(n), size_(n, 1) { std::iota(parent_.begin(), parent_.end(), 0); }

  int Find(int x) {
    while (parent_[x] != x) x = parent_[x] = parent_[parent_[x]];
    return x;
  }

  void Union(int a, int b) {
    a = Find(a);
    b = Find(b);
    if (a == b) return;
    if (size_[a] < size_[b]) std::swap(a, b);
    parent_[b] = a;
    size_[a] += size_[b];
  }

 private:
  std::vector<int> parent_;
  std::vector<int> size_;
};

// The edge from corner `corner` of face `face` to the next corner.
struct HalfEdge {
  std::uint64_t key;  // undirected edge (min << 32 | max): sorts like Topology::edges
  int face;
  int corner;
};

int CornerVertex(const Faces& faces, int face, int corner) { return faces(face, corner % 3); }

void CheckFaces(const Faces& faces, int num_vertices) {
  if (num_vertices < 0) throw Error("invalid vertex count " + std::to_string(num_vertices));
  if (faces.rows() == 0) throw Error("mesh has no faces");
  const std::string range = "[0, " + std::to_string(num_vertices) + ")";
  for (int f = 0; f < faces.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      if (faces(f, c) < 0 || faces(f, c) >= num_vertices) {
        throw Error("face " + std::to_string(f) + " has index " + std::to_string(faces(f, c)) +
                    " out of range " + range);
      }
      if (faces(f, c) == faces(f, (c + 1) % 3)) {
        throw Error("face " + std::to_string(f) + " repeats vertex " + std::to_string(faces(f, c)));
      }
    }
  }
}

std::vector<HalfEdge> SortedHalfEdges(const Faces& faces) {
  std::vector<HalfEdge> half_edges;
  half_edges.reserve(3 * static_cast<std::size_t>(faces.rows()));
  for (int f = 0; f < faces.rows(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int from = CornerVertex(faces, f, c), to = CornerVertex(faces, f, c + 1);
      const int lo = std::min(from, to), hi = std::max(from, to);
      half_edges.push_back({static_cast<std::uint64_t>(lo) << 32 | static_cast<std::uint32_t>(hi), f, c});
    }
  }
  // By face too, so that messages name the lowest faces and output is deterministic.
  std::sort(half_edges.begin(), half_edges.end(), [](const HalfEdge& a, const HalfEdge& b) {
    return a.key != b.key ? a.key < b.key : a.face < b.face;
  });
  return half_edges;
}

// Connects, across the interior edge of `h0` and `h1`, the corners at each end.
void JoinFans(const HalfEdge& h0, const HalfEdge& h1, UnionFind* corners) {
  // h0 runs a -> b and h1 runs b -> a: corner h0 sits at a, h1 + 1 at a, and so on.
  corners->Union(3 * h0.face + h0.corner, 3 * h1.face + (h1.corner + 1) % 3);
  corners->Union(3 * h0.face + (h0.corner + 1) % 3, 3 * h1.face + h1.corner);
}

// Adds the edge of the half-edge group [begin, end) and its hinge or boundary edge.
void AddEdge(const Faces& faces, const HalfEdge* begin, const HalfEdge* end, Topology* topology,
             UnionFind* corners, UnionFind* face_sets) {
  const int a = static_cast<int>(begin->key >> 32);
  const int b = static_cast<int>(begin->key & 0xffffffffu);
  topology->edges.push_back({a, b});
  const std::ptrdiff_t count = end - begin;
  if (count > 2) {
    throw Error("edge " + EdgeName(a, b) + " has " + std::to_string(count) +
                " incident faces (non-manifold edge)");
  }
  const HalfEdge& h0 = begin[0];
  const int from0 = CornerVertex(faces, h0.face, h0.corner);
  if (count == 1) {
    topology->boundary_edges.push_back({from0, CornerVertex(faces, h0.face, h0.corner + 1)});
    return;
  }
  const HalfEdge& h1 = begin[1];
  if (from0 == CornerVertex(faces, h1.face, h1.corner)) {
    throw Error("faces " + std::to_string(h0.face) + " and " + std::to_string(h1.face) + " traverse edge " +
                EdgeName(a, b) + " in the same direction (inconsistent orientation)");
  }
  // face0 is the face that runs from the smaller vertex to the larger, so i < j.
  const HalfEdge& forward = from0 == a ? h0 : h1;
  const HalfEdge& backward = from0 == a ? h1 : h0;
  const int k = CornerVertex(faces, forward.face, forward.corner + 2);
  const int l = CornerVertex(faces, backward.face, backward.corner + 2);
  if (k == l) {
    // Two faces on the same three vertices, oppositely oriented: a hinge folded onto
    // itself with no dihedral angle.
    throw Error("faces " + std::to_string(h0.face) + " and " + std::to_string(h1.face) +
                " have the same three vertices (duplicate face)");
  }
  topology->hinges.push_back({a, b, k, l, forward.face, backward.face});
  JoinFans(h0, h1, corners);
  face_sets->Union(h0.face, h1.face);
}

// Every vertex must be the apex of exactly one fan (disk or half-disk) of faces.
void CheckVertexFans(const Faces& faces, int num_vertices, UnionFind* corners) {
  std::vector<int> fans(num_vertices, 0);
  for (int corner = 0; corner < 3 * faces.rows(); ++corner) {
    if (corners->Find(corner) == corner) ++fans[CornerVertex(faces, corner / 3, corner % 3)];
  }
  for (int v = 0; v < num_vertices; ++v) {
    if (fans[v] == 0) throw Error("vertex " + std::to_string(v) + " is not used by any face");
    if (fans[v] > 1) {
      throw Error("vertex " + std::to_string(v) + " is non-manifold (its faces form " +
                  std::to_string(fans[v]) + " separate fans)");
    }
  }
}

// With one fan per vertex, every boundary vertex has exactly one outgoing boundary
// edge, so following them from any boundary edge closes a loop.
void BuildBoundaryLoops(Topology* topology) {
  std::vector<int> next(topology->num_vertices, -1);
  for (const auto& [from, to] : topology->boundary_edges) next[from] = to;
  std::vector<bool> visited(topology->num_vertices, false);
  for (const auto& edge : topology->boundary_edges) {
    if (visited[edge[0]]) continue;
    std::vector<int> loop;
    for (int v = edge[0]; !visited[v]; v = next[v]) {
      visited[v] = true;
      loop.push_back(v);
    }
    topology->boundary_loops.push_back(std::move(loop));
  }
}

// Components numbered in the order of their lowest face.
void LabelComponents(const Faces& faces, UnionFind* face_sets, Topology* topology) {
  std::vector<int> label(faces.rows(), -1);
  topology->vertex_component.assign(topology->num_vertices, -1);
  for (int f = 0; f < faces.rows(); ++f) {
    int& root_label = label[face_sets->Find(f)];
    if (root_label < 0) root_label = topology->num_components++;
    for (int c = 0; c < 3; ++c) topology->vertex_component[faces(f, c)] = root_label;
  }
}

}  // namespace

Topology Topology::FromFaces(const Faces& faces, int num_vertices) {
  CheckFaces(faces, num_vertices);
  Topology topology;
  topology.num_vertices = num_vertices;
  topology.faces = faces;

  const std::vector<HalfEdge> half_edges = SortedHalfEdges(faces);
  UnionFind corners(static_cast<int>(half_edges.size()));
  UnionFind face_sets(static_cast<int>(faces.rows()));
  for (std::size_t begin = 0, end = 0; begin < half_edges.size(); begin = end) {
    while (end < half_edges.size() && half_edges[end].key == half_edges[begin].key) ++end;
    AddEdge(faces, &half_edges[begin], half_edges.data() + end, &topology, &corners, &face_sets);
  }
  CheckVertexFans(faces, num_vertices, &corners);
  BuildBoundaryLoops(&topology);
  LabelComponents(faces, &face_sets, &topology);
  return topology;
}

bool Topology::SameConnectivity(const Faces& other_faces, int other_num_vertices) const {
  return other_num_vertices == num_vertices && other_faces.rows() == faces.rows() && other_faces == faces;
}

}  // namespace shellspace
