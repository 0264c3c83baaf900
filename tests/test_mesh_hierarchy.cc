// The mesh hierarchy: exact subdivision levels (recovered topology and shapes, and no
// level where the mesh is not a subdivision), the correspondence every level keeps,
// and the input checks.
#include <algorithm>
#include <array>
#include <set>

#include <gtest/gtest.h>

#include "shellspace/mesh_hierarchy.h"
#include "shellspace/procedural.h"
#include "shellspace/shape.h"
#include "shellspace/subdivision.h"
#include "test_util.h"

namespace shellspace {
namespace {

using testing::DataPath;
using testing::ErrorOf;

// The faces as a set of oriented triangles (each rotated to start at its smallest vertex).
std::set<std::array<int, 3>> OrientedTriangles(const Faces& faces) {
  std::set<std::array<int, 3>> out;
  for (int f = 0; f < faces.rows(); ++f) {
    std::array<int, 3> t{faces(f, 0), faces(f, 1), faces(f, 2)};
    std::rotate(t.begin(), std::min_element(t.begin(), t.end()), t.end());
    out.insert(t);
  }
  return out;
}

// Every level's correspondence with the one above: fine_vertex strictly increasing and
// in range, shapes the fine rows bit for bit, mask the fine entries.
void ExpectNested(const MeshHierarchy& h) {
  ASSERT_FALSE(h.levels.empty());
  for (size_t l = 1; l < h.levels.size(); ++l) {
    const MeshLevel& fine = h.levels[l - 1];
    const MeshLevel& coarse = h.levels[l];
    ASSERT_EQ(static_cast<int>(coarse.fine_vertex.size()), coarse.topology.num_vertices) << l;
    ASSERT_EQ(coarse.shapes.size(), fine.shapes.size()) << l;
    for (size_t i = 0; i < coarse.fine_vertex.size(); ++i) {
      ASSERT_GE(coarse.fine_vertex[i], 0);
      ASSERT_LT(coarse.fine_vertex[i], fine.topology.num_vertices);
      if (i > 0) ASSERT_LT(coarse.fine_vertex[i - 1], coarse.fine_vertex[i]);
      for (size_t s = 0; s < coarse.shapes.size(); ++s)
        ASSERT_EQ(coarse.shapes[s].row(i), fine.shapes[s].row(coarse.fine_vertex[i])) << l << " " << i;
      if (!fine.fixed.mask.empty())
        ASSERT_EQ(coarse.fixed.mask[i], fine.fixed.mask[coarse.fine_vertex[i]]);
    }
    EXPECT_EQ(coarse.fixed.mask.empty(), fine.fixed.mask.empty());
  }
}

struct Plate {
  Topology topology;
  std::vector<Positions> shapes;
};

// A 6 x 5 plate, flat and bent.
Plate SmallPlate() {
  const TriangleMesh mesh = MakePlate(6, 5);
  return {Topology::FromFaces(mesh.faces, static_cast<int>(mesh.vertices.rows())),
          {mesh.vertices, BendPlate(mesh.vertices, 1.0, 0.3)}};
}

TEST(SubdivisionLevels, OnceAndTwiceGiveBackThePlate) {
  const Plate plate = SmallPlate();
  const SubdividedShapes twice = SubdivideMidpoint(plate.topology, plate.shapes, 2);
  HierarchyOptions options;
  options.num_levels = 5;
  options.min_vertices = 3;
  const MeshHierarchy h = BuildMeshHierarchy(twice.topology, twice.shapes, FixedVertices(), options);
  ExpectNested(h);
  // Two exact levels, then nothing: the plate itself is no subdivision, and decimation
  // is not part of this test.
  ASSERT_GE(h.levels.size(), 3u);
  EXPECT_FALSE(h.levels[0].from_subdivision);
  EXPECT_TRUE(h.levels[1].from_subdivision);
  EXPECT_TRUE(h.levels[2].from_subdivision);
  if (h.levels.size() > 3) EXPECT_FALSE(h.levels[3].from_subdivision);
  const SubdividedShapes once = SubdivideMidpoint(plate.topology, plate.shapes, 1);
  for (const auto& [level, expected] : {std::pair{1, &once}, std::pair{2, (const SubdividedShapes*)nullptr}}) {
    const MeshLevel& got = h.levels[level];
    const Topology& topology = expected ? expected->topology : plate.topology;
    const std::vector<Positions>& shapes = expected ? expected->shapes : plate.shapes;
    EXPECT_EQ(got.topology.num_vertices, topology.num_vertices) << level;
    EXPECT_EQ(OrientedTriangles(got.topology.faces), OrientedTriangles(topology.faces)) << level;
    // SubdivideMidpoint's numbering is recovered: the faces row for row, the shapes exactly.
    EXPECT_EQ(got.topology.faces, topology.faces) << level;
    for (size_t s = 0; s < shapes.size(); ++s) EXPECT_EQ(got.shapes[s], shapes[s]) << level;
  }
}

// Detection uses the connectivity, not the numbering: the same subdivision with its
// vertices and faces shuffled gives the same coarse mesh (up to the renumbering).
TEST(SubdivisionLevels, FoundWhateverTheNumbering) {
  const Plate plate = SmallPlate();
  const SubdividedShapes once = SubdivideMidpoint(plate.topology, plate.shapes, 1);
  const int n = once.topology.num_vertices, nf = once.topology.num_faces();
  std::vector<int> order(n);  // new index of each vertex
  for (int v = 0; v < n; ++v) order[v] = static_cast<int>((static_cast<long>(v) * 37 + 11) % n);
  ASSERT_EQ(std::set<int>(order.begin(), order.end()).size(), static_cast<size_t>(n));  // a permutation
  Faces faces(nf, 3);
  for (int f = 0; f < nf; ++f) {
    const int g = (f * 7 + 3) % nf;  // nf = 240 is prime to 7
    for (int c = 0; c < 3; ++c) faces(f, c) = order[once.topology.faces(g, (c + f) % 3)];
  }
  std::vector<Positions> shapes;
  for (const Positions& x : once.shapes) {
    Positions y(n, 3);
    for (int v = 0; v < n; ++v) y.row(order[v]) = x.row(v);
    shapes.push_back(y);
  }
  HierarchyOptions options;
  options.min_vertices = 3;
  const MeshHierarchy h = BuildMeshHierarchy(Topology::FromFaces(faces, n), shapes, FixedVertices(), options);
  ExpectNested(h);
  ASSERT_EQ(h.levels.size(), 2u);
  const MeshLevel& coarse = h.levels[1];
  ASSERT_TRUE(coarse.from_subdivision);
  ASSERT_EQ(coarse.topology.num_vertices, plate.topology.num_vertices);
  // Coarse vertex i is shuffled fine vertex fine_vertex[i], i.e. plate vertex p with order[p] = that.
  std::vector<int> plate_vertex(plate.topology.num_vertices);
  for (int p = 0; p < plate.topology.num_vertices; ++p) {
    const auto it = std::find(coarse.fine_vertex.begin(), coarse.fine_vertex.end(), order[p]);
    ASSERT_NE(it, coarse.fine_vertex.end()) << "plate vertex " << p << " is not a coarse vertex";
    plate_vertex[it - coarse.fine_vertex.begin()] = p;
  }
  Faces mapped = coarse.topology.faces;
  for (int f = 0; f < mapped.rows(); ++f)
    for (int c = 0; c < 3; ++c) mapped(f, c) = plate_vertex[mapped(f, c)];
  EXPECT_EQ(OrientedTriangles(mapped), OrientedTriangles(plate.topology.faces));
}

TEST(SubdivisionLevels, NoneWhereTheMeshIsNoSubdivision) {
  HierarchyOptions options;
  options.min_vertices = 3;
  options.num_levels = 2;
  // The plate is no subdivision at all.
  const Plate plate = SmallPlate();
  // The sphere is the icosahedron subdivided, but its new vertices are pushed out to the
  // sphere: the connectivity of a subdivision without the midpoints.
  const TriangleMesh sphere = MakeSphere(2);
  const Topology sphere_topology = Topology::FromFaces(sphere.faces, static_cast<int>(sphere.vertices.rows()));
  // A subdivided plate whose second shape has one new vertex moved off its midpoint.
  const SubdividedShapes once = SubdivideMidpoint(plate.topology, plate.shapes, 1);
  std::vector<Positions> moved = once.shapes;
  moved[1](plate.topology.num_vertices + 5, 2) += 1e-6;
  struct Case {
    const char* name;
    const Topology* topology;
    std::vector<Positions> shapes;
  };
  for (const Case& c : {Case{"plate", &plate.topology, plate.shapes},
                        Case{"sphere", &sphere_topology, {sphere.vertices}},
                        Case{"moved midpoint", &once.topology, moved}}) {
    options.detect_subdivision = true;
    const MeshHierarchy h = BuildMeshHierarchy(*c.topology, c.shapes, FixedVertices(), options);
    for (const MeshLevel& level : h.levels) EXPECT_FALSE(level.from_subdivision) << c.name;
  }
  // The same subdivided plate with exact midpoints is one.
  const MeshHierarchy exact = BuildMeshHierarchy(once.topology, once.shapes, FixedVertices(), options);
  ASSERT_EQ(exact.levels.size(), 2u);
  EXPECT_TRUE(exact.levels[1].from_subdivision);
}

TEST(SubdivisionLevels, FixedMaskRestrictedAndTooSmallLevelsLeftOut) {
  const Plate plate = SmallPlate();
  const SubdividedShapes once = SubdivideMidpoint(plate.topology, plate.shapes, 1);
  FixedVertices fixed;
  fixed.mask.assign(once.topology.num_vertices, false);
  for (int v = 0; v < once.topology.num_vertices; v += 3) fixed.mask[v] = true;
  HierarchyOptions options;
  options.min_vertices = 3;
  const MeshHierarchy h = BuildMeshHierarchy(once.topology, once.shapes, fixed, options);
  ASSERT_EQ(h.levels.size(), 2u);
  ExpectNested(h);
  EXPECT_EQ(h.levels[1].fixed.motion, fixed.motion);
  // A coarse level below min_vertices is not built (nor a decimated one, whose target
  // is smaller still).
  options.min_vertices = plate.topology.num_vertices + 1;
  EXPECT_EQ(BuildMeshHierarchy(once.topology, once.shapes, fixed, options).levels.size(), 1u);
}

TEST(MeshHierarchy, RejectsBadInput) {
  const Plate plate = SmallPlate();
  EXPECT_NE(ErrorOf([&] { BuildMeshHierarchy(plate.topology, {}, FixedVertices()); }).find("no shapes"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] { BuildMeshHierarchy(plate.topology, {Positions(3, 3)}, FixedVertices()); })
                .find("shape 0 has 3 vertices"),
            std::string::npos);
  FixedVertices short_mask;
  short_mask.mask.assign(4, true);
  EXPECT_NE(ErrorOf([&] { BuildMeshHierarchy(plate.topology, plate.shapes, short_mask); }).find("mask"),
            std::string::npos);
  for (auto [change, message] : std::vector<std::pair<void (*)(HierarchyOptions*), const char*>>{
           {[](HierarchyOptions* o) { o->num_levels = 0; }, "num_levels"},
           {[](HierarchyOptions* o) { o->vertex_ratio = 1.0; }, "vertex_ratio"},
           {[](HierarchyOptions* o) { o->vertex_ratio = 0.0; }, "vertex_ratio"},
           {[](HierarchyOptions* o) { o->min_vertices = 2; }, "min_vertices"},
           {[](HierarchyOptions* o) { o->min_triangle_quality = 1.0; }, "min_triangle_quality"},
           {[](HierarchyOptions* o) { o->max_normal_deviation_degrees = 0.0; }, "max_normal_deviation"}}) {
    HierarchyOptions options;
    change(&options);
    EXPECT_NE(ErrorOf([&] { BuildMeshHierarchy(plate.topology, plate.shapes, FixedVertices(), options); })
                  .find(message),
              std::string::npos)
        << message;
  }
  // One level: the input alone, fine_vertex the identity.
  HierarchyOptions one;
  one.num_levels = 1;
  const MeshHierarchy h = BuildMeshHierarchy(plate.topology, plate.shapes, FixedVertices(), one);
  ASSERT_EQ(h.levels.size(), 1u);
  for (int v = 0; v < plate.topology.num_vertices; ++v) EXPECT_EQ(h.levels[0].fine_vertex[v], v);
  EXPECT_EQ(h.levels[0].shapes[1], plate.shapes[1]);
}

}  // namespace
}  // namespace shellspace
