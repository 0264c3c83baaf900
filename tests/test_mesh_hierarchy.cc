// The mesh hierarchy: exact subdivision levels (recovered topology and shapes, and no
// level where the mesh is not a subdivision), the correspondence every level keeps,
// and the input checks.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <set>
#include <string>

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
      if (!fine.fixed.mask.empty()) ASSERT_EQ(coarse.fixed.mask[i], fine.fixed.mask[coarse.fine_vertex[i]]);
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

// Two exact levels, then a decimated one: the plate itself is no subdivision.
TEST(SubdivisionLevels, OnceAndTwiceGiveBackThePlate) {
  const Plate plate = SmallPlate();
  const SubdividedShapes twice = SubdivideMidpoint(plate.topology, plate.shapes, 2);
  HierarchyOptions options;
  options.num_levels = 4;
  options.min_vertices = 10;
  const MeshHierarchy h = BuildMeshHierarchy(twice.topology, twice.shapes, FixedVertices(), options);
  ExpectNested(h);
  ASSERT_EQ(h.levels.size(), 4u);
  EXPECT_FALSE(h.levels[0].from_subdivision);
  EXPECT_TRUE(h.levels[1].from_subdivision);
  EXPECT_TRUE(h.levels[2].from_subdivision);
  EXPECT_FALSE(h.levels[3].from_subdivision);
  EXPECT_LE(h.levels[3].topology.num_vertices, std::ceil(0.25 * plate.topology.num_vertices));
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

// A mesh that SubdivideMidpoint did not make but that is a midpoint subdivision: the
// regular hexagon of 4 rings is the one of 2 rings subdivided (and that one the
// 1-ring hexagon), with vertices and faces in MakeHexagon's order.
TEST(SubdivisionLevels, FoundInTheRegularHexagon) {
  const TriangleMesh fine = MakeHexagon(4), coarse = MakeHexagon(2);
  HierarchyOptions options;
  options.num_levels = 3;
  options.min_vertices = 3;
  const MeshHierarchy h = BuildMeshHierarchy(Topology::FromFaces(fine.faces, static_cast<int>(fine.vertices.rows())),
                                             {fine.vertices}, FixedVertices(), options);
  ExpectNested(h);
  ASSERT_EQ(h.levels.size(), 3u);
  ASSERT_TRUE(h.levels[1].from_subdivision);
  EXPECT_TRUE(h.levels[2].from_subdivision);
  const MeshLevel& level = h.levels[1];
  ASSERT_EQ(level.topology.num_vertices, coarse.vertices.rows());
  // Each coarse vertex is at a vertex of MakeHexagon(2); the triangles are the same.
  std::vector<int> match(level.topology.num_vertices, -1);
  for (int v = 0; v < level.topology.num_vertices; ++v)
    for (int w = 0; w < coarse.vertices.rows(); ++w)
      if ((level.shapes[0].row(v) - coarse.vertices.row(w)).norm() < 1e-12) match[v] = w;
  Faces mapped = level.topology.faces;
  for (int f = 0; f < mapped.rows(); ++f)
    for (int c = 0; c < 3; ++c) {
      ASSERT_GE(match[mapped(f, c)], 0);
      mapped(f, c) = match[mapped(f, c)];
    }
  EXPECT_EQ(OrientedTriangles(mapped), OrientedTriangles(coarse.faces));
}

TEST(SubdivisionLevels, NoneWhereTheMeshIsNoSubdivision) {
  HierarchyOptions options;
  options.min_vertices = 3;
  options.num_levels = 2;
  // The plate is no subdivision at all, however regular (an 8 x 8 grid, each cell
  // split by a diagonal).
  const Plate plate = SmallPlate();
  const TriangleMesh grid = MakePlate(8, 8);
  const Topology grid_topology = Topology::FromFaces(grid.faces, static_cast<int>(grid.vertices.rows()));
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
  for (const Case& c :
       {Case{"plate", &plate.topology, plate.shapes}, Case{"grid", &grid_topology, {grid.vertices}},
        Case{"sphere", &sphere_topology, {sphere.vertices}}, Case{"moved midpoint", &once.topology, moved}}) {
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
  // Nor one where every vertex would be fixed: here only the new vertices are free.
  FixedVertices coarse_fixed;
  coarse_fixed.mask.assign(once.topology.num_vertices, false);
  for (int v = 0; v < plate.topology.num_vertices; ++v) coarse_fixed.mask[v] = true;
  EXPECT_EQ(BuildMeshHierarchy(once.topology, once.shapes, coarse_fixed, options).levels.size(), 1u);
  // A coarse level below min_vertices is not built (nor a decimated one, whose target
  // is smaller still).
  options.min_vertices = plate.topology.num_vertices + 1;
  EXPECT_EQ(BuildMeshHierarchy(once.topology, once.shapes, fixed, options).levels.size(), 1u);
}

TEST(MeshHierarchy, RejectsBadInput) {
  const Plate plate = SmallPlate();
  EXPECT_NE(ErrorOf([&] { BuildMeshHierarchy(plate.topology, {}, FixedVertices()); }).find("no shapes"),
            std::string::npos);
  EXPECT_NE(ErrorOf([&] {
              BuildMeshHierarchy(plate.topology, {Positions(3, 3)}, FixedVertices());
            }).find("shape 0 has 3 vertices"),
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
    EXPECT_NE(
        ErrorOf([&] { BuildMeshHierarchy(plate.topology, plate.shapes, FixedVertices(), options); }).find(message),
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

// Decimation.

int EulerCharacteristic(const Topology& t) { return t.num_vertices - static_cast<int>(t.edges.size()) + t.num_faces(); }

std::vector<bool> BoundaryVertices(const Topology& t) {
  std::vector<bool> on(t.num_vertices, false);
  for (const auto& [u, v] : t.boundary_edges) on[u] = on[v] = true;
  return on;
}

// Unit area-weighted vertex normals.
std::vector<Eigen::Vector3d> VertexNormals(const Topology& t, const Positions& x) {
  std::vector<Eigen::Vector3d> n(t.num_vertices, Eigen::Vector3d::Zero());
  for (int f = 0; f < t.num_faces(); ++f) {
    const Eigen::Vector3d a = x.row(t.faces(f, 0)), b = x.row(t.faces(f, 1)), c = x.row(t.faces(f, 2));
    for (int k = 0; k < 3; ++k) n[t.faces(f, k)] += (b - a).cross(c - a);
  }
  for (auto& v : n) v.normalize();
  return n;
}

// What every decimated level promises against the level above: nested, manifold
// (FromFaces accepted it), same Euler characteristic, boundary loops and components,
// boundary vertices exactly the fine boundary vertices that survive, and in every shape
// every coarse triangle of quality >= options.min_triangle_quality and with a normal
// within options.max_normal_deviation_degrees of the fine area-weighted vertex normal
// at each of its corners (no flip, nothing degenerate).
void ExpectDecimated(const MeshHierarchy& h, const HierarchyOptions& options, const std::string& name) {
  ExpectNested(h);
  const double cos_max = std::cos(options.max_normal_deviation_degrees * M_PI / 180.0);
  for (size_t l = 1; l < h.levels.size(); ++l) {
    const MeshLevel& fine = h.levels[l - 1];
    const MeshLevel& coarse = h.levels[l];
    EXPECT_FALSE(coarse.from_subdivision) << name;
    EXPECT_LT(coarse.topology.num_vertices, fine.topology.num_vertices) << name;
    EXPECT_EQ(EulerCharacteristic(coarse.topology), EulerCharacteristic(fine.topology)) << name;
    EXPECT_EQ(coarse.topology.boundary_loops.size(), fine.topology.boundary_loops.size()) << name;
    EXPECT_EQ(coarse.topology.num_components, fine.topology.num_components) << name;
    const std::vector<bool> fine_boundary = BoundaryVertices(fine.topology);
    const std::vector<bool> coarse_boundary = BoundaryVertices(coarse.topology);
    for (int v = 0; v < coarse.topology.num_vertices; ++v)
      EXPECT_EQ(coarse_boundary[v], fine_boundary[coarse.fine_vertex[v]]) << name << " vertex " << v;
    double worst_quality = 1, worst_cos = 1;
    for (size_t s = 0; s < fine.shapes.size(); ++s) {
      const std::vector<Eigen::Vector3d> normals = VertexNormals(fine.topology, fine.shapes[s]);
      const Positions& x = coarse.shapes[s];
      for (int f = 0; f < coarse.topology.num_faces(); ++f) {
        const int i = coarse.topology.faces(f, 0), j = coarse.topology.faces(f, 1), k = coarse.topology.faces(f, 2);
        const Eigen::Vector3d a = x.row(i), b = x.row(j), c = x.row(k);
        const Eigen::Vector3d cross = (b - a).cross(c - a);
        const double quality =
            2 * std::sqrt(3.0) * cross.norm() / ((b - a).squaredNorm() + (c - b).squaredNorm() + (a - c).squaredNorm());
        worst_quality = std::min(worst_quality, quality);
        for (int v : {i, j, k}) worst_cos = std::min(worst_cos, cross.normalized().dot(normals[coarse.fine_vertex[v]]));
      }
    }
    EXPECT_GE(worst_quality, options.min_triangle_quality) << name << " level " << l;
    EXPECT_GE(worst_cos, cos_max - 1e-12) << name << " level " << l;
  }
}

HierarchyOptions DecimationOnly(int num_levels) {
  HierarchyOptions options;
  options.num_levels = num_levels;
  options.detect_subdivision = false;
  options.min_vertices = 20;
  return options;
}

TEST(Decimation, KeepsCorrespondenceTopologyAndOrientationInEveryShape) {
  struct Case {
    const char* base;
    std::vector<const char*> others;
  };
  for (const Case& c : {Case{"plate.obj", {"plate_bent.obj", "plate_rolled.obj", "plate_bump.obj"}},
                        Case{"cylinder.obj", {"cylinder_twisted.obj"}}, Case{"sphere.obj", {}},
                        Case{"face.obj", {"face_smile.obj", "face_disgust.obj"}}}) {
    const Shape base = LoadShape(DataPath(c.base));
    std::vector<Positions> shapes{base.positions};
    for (const char* other : c.others) shapes.push_back(LoadCompatiblePositions(DataPath(other), base.topology));
    const HierarchyOptions options = DecimationOnly(3);
    const MeshHierarchy h = BuildMeshHierarchy(base.topology, shapes, FixedVertices(), options);
    EXPECT_EQ(h.levels.size(), 3u) << c.base;
    ExpectDecimated(h, options, c.base);
    // The first level reaches its target.
    if (h.levels.size() > 1) {
      EXPECT_LE(h.levels[1].topology.num_vertices, std::ceil(0.25 * base.topology.num_vertices) + 1) << c.base;
    }
  }
}

// Decimated far down (5% of the vertices per level), where collapses across the
// boundary would be among the cheap ones: the boundary rules still hold.
TEST(Decimation, BoundaryKeptWhenDecimatedFarDown) {
  for (const char* name : {"plate.obj", "cylinder.obj", "hexagon.obj"}) {
    const Shape base = LoadShape(DataPath(name));
    HierarchyOptions options = DecimationOnly(3);
    options.vertex_ratio = 0.05;
    options.min_vertices = 8;
    const MeshHierarchy h = BuildMeshHierarchy(base.topology, {base.positions}, FixedVertices(), options);
    EXPECT_GE(h.levels.size(), 2u) << name;
    ExpectDecimated(h, options, name);
  }
}

// Whatever order the faces come in (CGAL's mesh is built face by face).
TEST(Decimation, AnyFaceOrder) {
  const Shape plate = LoadShape(DataPath("plate.obj"));
  const Positions bent = LoadCompatiblePositions(DataPath("plate_bent.obj"), plate.topology);
  const int nf = plate.topology.num_faces();
  Faces shuffled(nf, 3);
  for (int f = 0; f < nf; ++f) shuffled.row(f) = plate.topology.faces.row((f * 13 + 5) % nf);  // 800 is prime to 13
  const Topology topology = Topology::FromFaces(shuffled, plate.topology.num_vertices);
  const HierarchyOptions options = DecimationOnly(3);
  const MeshHierarchy h = BuildMeshHierarchy(topology, {plate.positions, bent}, FixedVertices(), options);
  EXPECT_EQ(h.levels.size(), 3u);
  ExpectDecimated(h, options, "shuffled plate");
}

TEST(Decimation, PlateKeepsItsCorners) {
  const Shape plate = LoadShape(DataPath("plate.obj"));
  const Positions bent = LoadCompatiblePositions(DataPath("plate_bent.obj"), plate.topology);
  const MeshHierarchy h =
      BuildMeshHierarchy(plate.topology, {plate.positions, bent}, FixedVertices(), DecimationOnly(3));
  ASSERT_EQ(h.levels.size(), 3u);
  // The corners of the fine plate: its boundary vertices with two incident faces at most.
  std::vector<int> valence(plate.topology.num_vertices, 0);
  for (int f = 0; f < plate.topology.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) ++valence[plate.topology.faces(f, k)];
  const Eigen::Vector3d lo = plate.positions.colwise().minCoeff(), hi = plate.positions.colwise().maxCoeff();
  int corners = 0;
  for (int v = 0; v < plate.topology.num_vertices; ++v) {
    const Eigen::Vector3d x = plate.positions.row(v);
    if ((x.x() != lo.x() && x.x() != hi.x()) || (x.y() != lo.y() && x.y() != hi.y())) continue;
    ++corners;
    // Vertex v of level 0 is in the coarsest level.
    int index = v;
    for (size_t l = 1; l < h.levels.size() && index >= 0; ++l) {
      const auto& map = h.levels[l].fine_vertex;
      const auto it = std::lower_bound(map.begin(), map.end(), index);
      index = it != map.end() && *it == index ? static_cast<int>(it - map.begin()) : -1;
    }
    EXPECT_GE(index, 0) << "corner " << v << " was removed";
  }
  EXPECT_EQ(corners, 4);
}

// The bump is a feature of one shape: decimating the flat hexagon with the bumped one
// keeps more vertices under the bump than decimating the flat one with itself.
TEST(Decimation, FeaturesOfAnyShapeKept) {
  const Shape flat = LoadShape(DataPath("hexagon.obj"));
  const Positions bump = LoadCompatiblePositions(DataPath("hexagon_bump.obj"), flat.topology);
  HierarchyOptions options = DecimationOnly(2);
  auto under_bump = [&](const std::vector<Positions>& shapes) {
    const MeshHierarchy h = BuildMeshHierarchy(flat.topology, shapes, FixedVertices(), options);
    EXPECT_EQ(h.levels.size(), 2u);
    ExpectDecimated(h, options, "hexagon");
    int count = 0;
    for (int v : h.levels.back().fine_vertex) count += flat.positions.row(v).norm() < 0.6 ? 1 : 0;
    return count;
  };
  const int with_bump = under_bump({flat.positions, bump});
  const int without = under_bump({flat.positions, flat.positions});
  EXPECT_GT(with_bump, without + without / 2) << with_bump << " vs " << without;
}

TEST(Decimation, VerticesRemovedOnlyIntoTheirOwnKind) {
  const Shape plate = LoadShape(DataPath("plate.obj"));
  const Positions bent = LoadCompatiblePositions(DataPath("plate_bent.obj"), plate.topology);
  const Eigen::Vector3d lo = plate.positions.colwise().minCoeff(), hi = plate.positions.colwise().maxCoeff();
  const Eigen::Vector3d centre = 0.5 * (lo + hi);
  FixedVertices fixed;
  fixed.mask.assign(plate.topology.num_vertices, false);
  // A fixed strip along x = min with one free vertex in it, and one fixed vertex in the
  // middle of the free part.
  const Eigen::Vector3d in_strip(lo.x() + 0.1 * (hi.x() - lo.x()), centre.y(), lo.z());
  int lone = -1, lone_free = -1;
  for (int v = 0; v < plate.topology.num_vertices; ++v) {
    const Eigen::Vector3d x = plate.positions.row(v);
    if (x.x() < lo.x() + 0.25 * (hi.x() - lo.x())) fixed.mask[v] = true;
    if (lone < 0 || (x - centre).norm() < (plate.positions.row(lone).transpose() - centre).norm()) lone = v;
    if (lone_free < 0 || (x - in_strip).norm() < (plate.positions.row(lone_free).transpose() - in_strip).norm())
      lone_free = v;
  }
  fixed.mask[lone] = true;
  fixed.mask[lone_free] = false;
  const HierarchyOptions options = DecimationOnly(2);
  const MeshHierarchy h = BuildMeshHierarchy(plate.topology, {plate.positions, bent}, fixed, options);
  ASSERT_EQ(h.levels.size(), 2u);
  ExpectDecimated(h, options, "plate");
  const MeshLevel& coarse = h.levels[1];
  EXPECT_TRUE(std::binary_search(coarse.fine_vertex.begin(), coarse.fine_vertex.end(), lone));
  EXPECT_TRUE(std::binary_search(coarse.fine_vertex.begin(), coarse.fine_vertex.end(), lone_free));
  int fixed_fine = 0, fixed_coarse = 0;
  for (bool b : fixed.mask) fixed_fine += b;
  for (bool b : coarse.fixed.mask) fixed_coarse += b;
  EXPECT_GT(fixed_coarse, 1);
  EXPECT_LT(fixed_coarse, fixed_fine);  // the strip itself is decimated
  // The fixed/free interface survives: some coarse edge joins a fixed and a free vertex.
  bool interface = false;
  for (const auto& [u, v] : coarse.topology.edges) interface |= coarse.fixed.mask[u] != coarse.fixed.mask[v];
  EXPECT_TRUE(interface);
}

TEST(Decimation, Deterministic) {
  const Shape face = LoadShape(DataPath("face.obj"));
  const Positions smile = LoadCompatiblePositions(DataPath("face_smile.obj"), face.topology);
  const MeshHierarchy a =
      BuildMeshHierarchy(face.topology, {face.positions, smile}, FixedVertices(), DecimationOnly(3));
  const MeshHierarchy b =
      BuildMeshHierarchy(face.topology, {face.positions, smile}, FixedVertices(), DecimationOnly(3));
  ASSERT_EQ(a.levels.size(), b.levels.size());
  for (size_t l = 0; l < a.levels.size(); ++l) {
    EXPECT_EQ(a.levels[l].fine_vertex, b.levels[l].fine_vertex);
    EXPECT_EQ(a.levels[l].topology.faces, b.levels[l].topology.faces);
    for (size_t s = 0; s < 2; ++s) EXPECT_EQ(a.levels[l].shapes[s], b.levels[l].shapes[s]);
  }
}

}  // namespace
}  // namespace shellspace
