// Vertex rings and boxes (shellspace/vertex_selection.h) against independent
// computations: rings by repeated growth over the faces and by the closed-form ring
// sizes of the hexagon's triangular lattice, boxes by grid counts and by the
// complement of the box.
#include "shellspace/vertex_selection.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "shellspace/procedural.h"
#include "test_util.h"

namespace shellspace {
namespace {

// The n-ring grown n times by every face touching it (each edge is an edge of a
// face): the mask of vertices at most n edges away, without a graph search.
std::vector<int> BruteForceRing(const Faces& faces, int num_vertices, int vertex, int n) {
  std::vector<bool> in(num_vertices, false);
  in[vertex] = true;
  for (int step = 0; step < n; ++step) {
    std::vector<bool> grown = in;
    for (Eigen::Index f = 0; f < faces.rows(); ++f)
      if (in[faces(f, 0)] || in[faces(f, 1)] || in[faces(f, 2)])
        for (int c = 0; c < 3; ++c) grown[faces(f, c)] = true;
    in.swap(grown);
  }
  std::vector<int> ring;
  for (int v = 0; v < num_vertices; ++v)
    if (in[v]) ring.push_back(v);
  return ring;
}

TEST(VertexRing, MatchesBruteForceGrowthOverTheFaces) {
  for (const TriangleMesh& mesh : {MakePlate(7, 5), MakeCylinder(9, 4), MakeSphere(2), MakeFace(6)}) {
    const int m = static_cast<int>(mesh.vertices.rows());
    const Topology topology = Topology::FromFaces(mesh.faces, m);
    for (int vertex : {0, m / 3, m - 1})
      for (int n : {0, 1, 2, 3, 5, 40})
        EXPECT_EQ(VertexRing(topology, vertex, n), BruteForceRing(mesh.faces, m, vertex, n))
            << m << " vertices, vertex " << vertex << ", n " << n;
  }
}

TEST(VertexRing, HexagonRingsHaveTheLatticeSizes) {
  // Around the centre of the triangular lattice, the n-ring is the hexagon of n rings:
  // 3 n (n + 1) + 1 vertices; beyond the mesh's 10 rings, every vertex.
  const TriangleMesh hexagon = MakeHexagon(10);
  const Topology topology = Topology::FromFaces(hexagon.faces, hexagon.vertices.rows());
  int centre = -1;
  hexagon.vertices.rowwise().norm().minCoeff(&centre);
  for (int n = 0; n <= 12; ++n) {
    const std::vector<int> ring = VertexRing(topology, centre, n);
    const int rings = std::min(n, 10);
    EXPECT_EQ(static_cast<int>(ring.size()), 3 * rings * (rings + 1) + 1) << "n " << n;
    EXPECT_TRUE(std::is_sorted(ring.begin(), ring.end()));
    // Exactly the vertices within the hexagon of radius n edges (0.1 each), in the
    // hexagon's own norm: max over the three lattice directions of |projection|.
    for (int v = 0; v < topology.num_vertices; ++v) {
      const double x = hexagon.vertices(v, 0), y = hexagon.vertices(v, 1);
      const double b = y / (0.1 * std::sqrt(3.0) / 2.0), a = x / 0.1 - 0.5 * b;
      const double lattice = std::max({std::abs(a), std::abs(b), std::abs(a + b)});
      EXPECT_EQ(std::binary_search(ring.begin(), ring.end(), v), lattice <= n + 1e-9) << "vertex " << v << ", n " << n;
    }
  }
}

TEST(VertexRing, NonPositiveNIsTheVertexAndBadVerticesThrow) {
  const TriangleMesh plate = MakePlate(3, 3);
  const Topology topology = Topology::FromFaces(plate.faces, plate.vertices.rows());
  EXPECT_EQ(VertexRing(topology, 5, 0), std::vector<int>{5});
  EXPECT_EQ(VertexRing(topology, 5, -2), std::vector<int>{5});
  for (int bad : {-1, 16}) {
    try {
      VertexRing(topology, bad, 1);
      ADD_FAILURE() << "vertex " << bad << " accepted";
    } catch (const Error& e) {
      EXPECT_EQ(std::string(e.what()), "ring: vertex " + std::to_string(bad) + " out of range [0, 16)");
    }
  }
}

TEST(VerticesInBox, GridCountsWithTheBoundsIncluded) {
  // The 21 x 21 grid of the unit square at multiples of 1/20 (exact in binary at the
  // bounds used): columns 5..10 and rows 0..20, or rows 4..8 of them.
  const TriangleMesh plate = MakePlate(20, 20);
  const std::vector<int> columns =
      VerticesInBox(plate.vertices, Eigen::Vector3d(0.25, 0.0, 0.0), Eigen::Vector3d(0.5, 1.0, 0.0));
  ASSERT_EQ(columns.size(), 6u * 21u);
  for (int v : columns) EXPECT_TRUE(v % 21 >= 5 && v % 21 <= 10) << v;
  EXPECT_EQ(VerticesInBox(plate.vertices, Eigen::Vector3d(0.25, 0.2, -1.0), Eigen::Vector3d(0.5, 0.4, 1.0)).size(),
            6u * 5u);
  EXPECT_TRUE(VerticesInBox(plate.vertices, Eigen::Vector3d(0.0, 0.0, 1e-9), Eigen::Vector3d(1.0, 1.0, 1.0)).empty());
  EXPECT_TRUE(VerticesInBox(plate.vertices, Eigen::Vector3d(0.6, 0.0, 0.0), Eigen::Vector3d(0.5, 1.0, 0.0)).empty());
}

TEST(VerticesInBox, RandomBoxesPartitionTheVerticesWithTheirComplement) {
  // A vertex is in the box iff it is outside none of its six half-spaces: the box and
  // the vertices beyond some face of it are disjoint and cover every vertex.
  std::mt19937 rng(31);
  const TriangleMesh sphere = MakeSphere(2);
  const Positions points = testing::Perturb(sphere.vertices, 0.05, &rng);
  std::uniform_real_distribution<double> u(-1.1, 1.1);
  for (int trial = 0; trial < 20; ++trial) {
    Eigen::Vector3d lo(u(rng), u(rng), u(rng)), hi(u(rng), u(rng), u(rng));
    const Eigen::Vector3d min = lo.cwiseMin(hi), max = lo.cwiseMax(hi);
    const std::vector<int> inside = VerticesInBox(points, min, max);
    EXPECT_TRUE(std::is_sorted(inside.begin(), inside.end()));
    for (int v = 0; v < points.rows(); ++v) {
      const Eigen::Vector3d p = points.row(v).transpose();
      const bool beyond = (p - max).maxCoeff() > 0.0 || (min - p).maxCoeff() > 0.0;
      EXPECT_NE(std::binary_search(inside.begin(), inside.end(), v), beyond) << "trial " << trial << ", vertex " << v;
    }
  }
}

}  // namespace
}  // namespace shellspace
