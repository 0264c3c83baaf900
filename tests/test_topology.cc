// Tests of Topology::FromFaces and SameConnectivity on meshes built by hand.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <initializer_list>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "shellspace/topology.h"

namespace shellspace {
namespace {

Faces MakeFaces(std::initializer_list<std::array<int, 3>> rows) {
  Faces faces(static_cast<Eigen::Index>(rows.size()), 3);
  Eigen::Index f = 0;
  for (const auto& row : rows) faces.row(f++) << row[0], row[1], row[2];
  return faces;
}

// True if face row `f` is (a, b, c) up to a cyclic rotation.
bool IsCyclic(const Faces& faces, int f, int a, int b, int c) {
  for (int r = 0; r < 3; ++r) {
    if (faces(f, r) == a && faces(f, (r + 1) % 3) == b && faces(f, (r + 2) % 3) == c) return true;
  }
  return false;
}

// The documented hinge convention, for every hinge.
void ExpectHingeConvention(const Topology& t) {
  for (const Hinge& h : t.hinges) {
    EXPECT_LT(h.i, h.j);
    EXPECT_TRUE(IsCyclic(t.faces, h.face0, h.i, h.j, h.k)) << "face0 " << h.face0;
    EXPECT_TRUE(IsCyclic(t.faces, h.face1, h.j, h.i, h.l)) << "face1 " << h.face1;
    EXPECT_NE(h.face0, h.face1);
  }
}

// Edges sorted and unique with v0 < v1; every face edge present; hinges plus
// boundary edges account for every edge once.
void ExpectEdgeInvariants(const Topology& t) {
  for (std::size_t e = 0; e < t.edges.size(); ++e) {
    EXPECT_LT(t.edges[e][0], t.edges[e][1]);
    if (e > 0) {
      EXPECT_LT(t.edges[e - 1], t.edges[e]);
    }
  }
  std::set<std::array<int, 2>> face_edges;
  for (int f = 0; f < t.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) {
      const int a = t.faces(f, c), b = t.faces(f, (c + 1) % 3);
      face_edges.insert({std::min(a, b), std::max(a, b)});
    }
  }
  const std::vector<std::array<int, 2>> expected(face_edges.begin(), face_edges.end());
  EXPECT_EQ(expected, t.edges);
  EXPECT_EQ(t.hinges.size() + t.boundary_edges.size(), t.edges.size());
  // 3F half-edges: two per hinge, one per boundary edge.
  EXPECT_EQ(2 * t.hinges.size() + t.boundary_edges.size(), 3u * static_cast<unsigned>(t.num_faces()));
}

// Each boundary edge runs as in its face, and each loop steps along boundary edges.
void ExpectBoundaryInvariants(const Topology& t) {
  std::set<std::pair<int, int>> directed_face_edges;
  for (int f = 0; f < t.num_faces(); ++f) {
    for (int c = 0; c < 3; ++c) directed_face_edges.insert({t.faces(f, c), t.faces(f, (c + 1) % 3)});
  }
  std::set<std::pair<int, int>> boundary;
  for (const auto& [a, b] : t.boundary_edges) {
    EXPECT_TRUE(directed_face_edges.count({a, b})) << a << " -> " << b;
    boundary.insert({a, b});
  }
  std::size_t loop_vertices = 0;
  for (const std::vector<int>& loop : t.boundary_loops) {
    ASSERT_GE(loop.size(), 3u);
    for (std::size_t s = 0; s < loop.size(); ++s) {
      EXPECT_TRUE(boundary.count({loop[s], loop[(s + 1) % loop.size()]}))
          << loop[s] << " -> " << loop[(s + 1) % loop.size()];
    }
    loop_vertices += loop.size();
  }
  EXPECT_EQ(loop_vertices, t.boundary_edges.size());
}

Topology Build(const Faces& faces, int num_vertices) {
  Topology t = Topology::FromFaces(faces, num_vertices);
  ExpectHingeConvention(t);
  ExpectEdgeInvariants(t);
  ExpectBoundaryInvariants(t);
  EXPECT_EQ(t.num_vertices, num_vertices);
  EXPECT_EQ(t.faces, faces);
  EXPECT_EQ(t.vertex_component.size(), static_cast<std::size_t>(num_vertices));
  return t;
}

int EulerCharacteristic(const Topology& t) {
  return t.num_vertices - static_cast<int>(t.edges.size()) + t.num_faces();
}

// nx x ny quads, each split into two triangles, vertices row by row.
Faces GridFaces(int nx, int ny) {
  Faces faces(2 * nx * ny, 3);
  int f = 0;
  for (int y = 0; y < ny; ++y) {
    for (int x = 0; x < nx; ++x) {
      const int v00 = y * (nx + 1) + x, v10 = v00 + 1, v01 = v00 + nx + 1, v11 = v01 + 1;
      faces.row(f++) << v00, v10, v11;
      faces.row(f++) << v00, v11, v01;
    }
  }
  return faces;
}

// n quads between an inner ring (0 .. n-1) and an outer ring (n .. 2n-1).
Faces AnnulusFaces(int n) {
  Faces faces(2 * n, 3);
  for (int s = 0; s < n; ++s) {
    const int i0 = s, i1 = (s + 1) % n, o0 = n + s, o1 = n + (s + 1) % n;
    faces.row(2 * s) << i0, o0, o1;
    faces.row(2 * s + 1) << i0, o1, i1;
  }
  return faces;
}

std::string FromFacesError(const Faces& faces, int num_vertices) {
  try {
    Topology::FromFaces(faces, num_vertices);
  } catch (const Error& e) {
    return e.what();
  }
  return "(no error)";
}

TEST(Topology, OneTriangle) {
  const Topology t = Build(MakeFaces({{0, 1, 2}}), 3);
  EXPECT_EQ(t.edges, (std::vector<std::array<int, 2>>{{0, 1}, {0, 2}, {1, 2}}));
  EXPECT_TRUE(t.hinges.empty());
  // Oriented as in the face, listed in edge order.
  EXPECT_EQ(t.boundary_edges, (std::vector<std::array<int, 2>>{{0, 1}, {2, 0}, {1, 2}}));
  ASSERT_EQ(t.boundary_loops.size(), 1u);
  EXPECT_EQ(t.boundary_loops[0], (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(t.num_components, 1);
  EXPECT_EQ(t.vertex_component, (std::vector<int>{0, 0, 0}));
  EXPECT_EQ(t.num_faces(), 1);
}

TEST(Topology, TwoTrianglesHinge) {
  // Edge 1-2 runs 1 -> 2 in face 0 and 2 -> 1 in face 1.
  const Topology t = Build(MakeFaces({{0, 1, 2}, {2, 1, 3}}), 4);
  EXPECT_EQ(t.edges.size(), 5u);
  ASSERT_EQ(t.hinges.size(), 1u);
  const Hinge& h = t.hinges[0];
  EXPECT_EQ(h.i, 1);
  EXPECT_EQ(h.j, 2);
  EXPECT_EQ(h.k, 0);
  EXPECT_EQ(h.l, 3);
  EXPECT_EQ(h.face0, 0);
  EXPECT_EQ(h.face1, 1);
  EXPECT_EQ(t.boundary_edges.size(), 4u);
  ASSERT_EQ(t.boundary_loops.size(), 1u);
  EXPECT_EQ(t.boundary_loops[0], (std::vector<int>{0, 1, 3, 2}));
  EXPECT_EQ(t.num_components, 1);
}

TEST(Topology, HingeFace0IsTheFaceRunningFromTheSmallerVertex) {
  // Same quad, but face 0 traverses the shared edge 2 -> 1.
  const Topology t = Build(MakeFaces({{2, 1, 0}, {1, 2, 3}}), 4);
  ASSERT_EQ(t.hinges.size(), 1u);
  const Hinge& h = t.hinges[0];
  EXPECT_EQ(h.i, 1);
  EXPECT_EQ(h.j, 2);
  EXPECT_EQ(h.face0, 1);
  EXPECT_EQ(h.face1, 0);
  EXPECT_EQ(h.k, 3);
  EXPECT_EQ(h.l, 0);
}

TEST(Topology, ClosedTetrahedron) {
  const Topology t = Build(MakeFaces({{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}}), 4);
  EXPECT_EQ(t.edges.size(), 6u);
  EXPECT_EQ(t.hinges.size(), t.edges.size());
  EXPECT_TRUE(t.boundary_edges.empty());
  EXPECT_TRUE(t.boundary_loops.empty());
  EXPECT_EQ(EulerCharacteristic(t), 2);
  EXPECT_EQ(t.num_components, 1);
}

TEST(Topology, ClosedOctahedron) {
  // 0/1 = +-x, 2/3 = +-y, 4/5 = +-z, outward orientation.
  const Faces faces =
      MakeFaces({{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4}, {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}});
  const Topology t = Build(faces, 6);
  EXPECT_EQ(t.edges.size(), 12u);
  EXPECT_EQ(t.hinges.size(), 12u);
  EXPECT_TRUE(t.boundary_loops.empty());
  EXPECT_EQ(EulerCharacteristic(t), 2);
  EXPECT_EQ(t.vertex_component, std::vector<int>(6, 0));
}

TEST(Topology, GridPlate) {
  const int nx = 7, ny = 4;
  const Topology t = Build(GridFaces(nx, ny), (nx + 1) * (ny + 1));
  const int boundary = 2 * (nx + ny);
  ASSERT_EQ(t.boundary_loops.size(), 1u);
  EXPECT_EQ(t.boundary_loops[0].size(), static_cast<std::size_t>(boundary));
  EXPECT_EQ(t.boundary_edges.size(), static_cast<std::size_t>(boundary));
  EXPECT_EQ(2 * t.edges.size(), 3u * t.num_faces() + boundary);  // E = 3F/2 + B/2
  EXPECT_EQ(EulerCharacteristic(t), 1);
  EXPECT_EQ(t.num_components, 1);
  // Counterclockwise faces give a counterclockwise outer loop: 0 -> 1 along y = 0.
  const std::vector<int>& loop = t.boundary_loops[0];
  const auto zero = std::find(loop.begin(), loop.end(), 0);
  ASSERT_NE(zero, loop.end());
  EXPECT_EQ(zero + 1 == loop.end() ? loop.front() : *(zero + 1), 1);
}

TEST(Topology, AnnulusHasTwoBoundaryLoops) {
  const int n = 9;
  const Topology t = Build(AnnulusFaces(n), 2 * n);
  ASSERT_EQ(t.boundary_loops.size(), 2u);
  std::vector<std::set<int>> loops;
  for (const auto& loop : t.boundary_loops) {
    EXPECT_EQ(loop.size(), static_cast<std::size_t>(n));
    loops.emplace_back(loop.begin(), loop.end());
  }
  std::set<int> inner, outer;
  for (int s = 0; s < n; ++s) {
    inner.insert(s);
    outer.insert(n + s);
  }
  EXPECT_TRUE((loops[0] == inner && loops[1] == outer) || (loops[0] == outer && loops[1] == inner));
  EXPECT_EQ(EulerCharacteristic(t), 0);
  EXPECT_EQ(t.num_components, 1);
}

TEST(Topology, TwoDisjointTrianglesAreTwoComponents) {
  const Topology t = Build(MakeFaces({{3, 4, 5}, {0, 1, 2}}), 6);
  EXPECT_EQ(t.num_components, 2);
  // Numbered by lowest face: the triangle of face 0 is component 0.
  EXPECT_EQ(t.vertex_component, (std::vector<int>{1, 1, 1, 0, 0, 0}));
  EXPECT_EQ(t.boundary_loops.size(), 2u);
}

TEST(Topology, LargeGrid) {
  const int nx = 250, ny = 200;  // 100000 faces
  const Topology t = Build(GridFaces(nx, ny), (nx + 1) * (ny + 1));
  EXPECT_EQ(t.num_faces(), 100000);
  EXPECT_EQ(2 * t.edges.size(), 3u * t.num_faces() + 2 * (nx + ny));
  EXPECT_EQ(t.hinges.size(), t.edges.size() - 2 * (nx + ny));
  ASSERT_EQ(t.boundary_loops.size(), 1u);
  EXPECT_EQ(t.boundary_loops[0].size(), static_cast<std::size_t>(2 * (nx + ny)));
}

TEST(TopologyRejects, NoFaces) { EXPECT_EQ(FromFacesError(Faces(0, 3), 3), "mesh has no faces"); }

TEST(TopologyRejects, NegativeVertexCount) {
  EXPECT_EQ(FromFacesError(MakeFaces({{0, 1, 2}}), -1), "invalid vertex count -1");
}

TEST(TopologyRejects, IndexOutOfRange) {
  EXPECT_EQ(FromFacesError(MakeFaces({{0, 1, 2}, {2, 1, 9}}), 4), "face 1 has index 9 out of range [0, 4)");
  EXPECT_EQ(FromFacesError(MakeFaces({{0, -1, 2}}), 4), "face 0 has index -1 out of range [0, 4)");
}

TEST(TopologyRejects, RepeatedVertex) {
  EXPECT_EQ(FromFacesError(MakeFaces({{0, 1, 2}, {3, 1, 3}}), 4), "face 1 repeats vertex 3");
}

TEST(TopologyRejects, NonManifoldEdge) {
  EXPECT_EQ(FromFacesError(MakeFaces({{0, 1, 2}, {1, 0, 3}, {1, 0, 4}}), 5),
            "edge (0, 1) has 3 incident faces (non-manifold edge)");
}

TEST(TopologyRejects, InconsistentOrientation) {
  EXPECT_EQ(FromFacesError(MakeFaces({{0, 1, 2}, {3, 2, 4}, {1, 2, 3}}), 5),
            "faces 0 and 2 traverse edge (1, 2) in the same direction (inconsistent orientation)");
}

TEST(TopologyRejects, BowtieVertex) {
  EXPECT_EQ(FromFacesError(MakeFaces({{0, 1, 2}, {0, 3, 4}}), 5),
            "vertex 0 is non-manifold (its faces form 2 separate fans)");
}

TEST(TopologyRejects, TwoClosedFansAtOneVertex) {
  // Two tetrahedra glued at vertex 0 only: every edge is fine, vertex 0 is not.
  const Faces faces =
      MakeFaces({{0, 2, 1}, {0, 1, 3}, {0, 3, 2}, {1, 2, 3}, {0, 5, 4}, {0, 4, 6}, {0, 6, 5}, {4, 5, 6}});
  EXPECT_EQ(FromFacesError(faces, 7), "vertex 0 is non-manifold (its faces form 2 separate fans)");
}

TEST(TopologyRejects, DuplicateFace) {
  // A triangle and its reverse close up into a two-face "surface" whose hinges have
  // k == l and no dihedral angle.
  EXPECT_EQ(FromFacesError(MakeFaces({{0, 1, 2}, {0, 2, 1}}), 3),
            "faces 0 and 1 have the same three vertices (duplicate face)");
}

TEST(TopologyRejects, UnusedVertex) {
  EXPECT_EQ(FromFacesError(MakeFaces({{0, 1, 3}}), 4), "vertex 2 is not used by any face");
}

TEST(Topology, SameConnectivity) {
  const Faces faces = GridFaces(3, 2);
  const Topology t = Topology::FromFaces(faces, 12);
  EXPECT_TRUE(t.SameConnectivity(faces, 12));
  EXPECT_FALSE(t.SameConnectivity(faces, 13));
  EXPECT_FALSE(t.SameConnectivity(faces.topRows(faces.rows() - 1), 12));
  Faces changed = faces;
  changed(4, 1) = 11;
  EXPECT_FALSE(t.SameConnectivity(changed, 12));
  Faces reordered = faces;
  reordered.row(0).swap(reordered.row(1));
  EXPECT_FALSE(t.SameConnectivity(reordered, 12));
  Faces rotated = faces;  // same triangles, other starting corner
  rotated.row(2) << faces(2, 1), faces(2, 2), faces(2, 0);
  EXPECT_FALSE(t.SameConnectivity(rotated, 12));
}

}  // namespace
}  // namespace shellspace
