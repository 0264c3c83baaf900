// Multiresolution against single-level interpolation on large meshes (issue 26): one
// geodesic per process, timed as a whole solve, one CSV row (header with --header),
// with the process's peak resident memory.
//
//   bench_multires SCENE ROUNDS K LEVELS [HIERARCHY] [TRANSFER]
//     SCENE: plate (data/plate.obj, 441 vertices, subdivided ROUNDS times, then bent by
//     BendPlate(pi/2, pi/6) as in the study; eta = 1e-3, boundary free) | faces
//     (../shared/data/faces neutral -> smile subdivided ROUNDS times, eta = 1/3, the
//     outer boundary loop fixed, as in bench_interpolation);
//     LEVELS: 1 single level, N >= 2 levels;
//     HIERARCHY: built (default: InterpolationOptions::levels = N, the hierarchy
//     BuildMeshHierarchy makes: exact subdivision levels for the faces, decimation for
//     the plate, whose bent shape is not a subdivided one) | subdivision (the exact
//     subdivision levels of the topology, for both);
//     TRANSFER (subdivision only): local (default) | global | none, the prolongation's
//     detail.
// The level column lists vertices:iterations+coarse iterations:seconds:initial EL
// residual per level, finest first. scripts/performance.sh runs the configurations of docs/performance.md.
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "multires/multires_interpolation.h"
#include "shellspace/interpolation.h"
#include "shellspace/procedural.h"
#include "shellspace/shape.h"
#include "shellspace/subdivision.h"
#include "shellspace/vertex_selection.h"

namespace shellspace {
namespace {

struct Scene {
  Topology base;  // the mesh before subdivision
  std::vector<Positions> base_shapes;
  std::vector<bool> base_fixed;
  Material material;
};

bool LoadScene(const std::string& name, Scene* scene) {
  if (name == "plate") {
    const Shape plate = LoadShape(std::string(SHELLSPACE_DATA_DIR) + "/plate.obj");
    scene->base = plate.topology;
    scene->base_shapes = {plate.positions};
    scene->material = Material();
    return true;
  }
  if (name == "faces") {
    const std::string dir = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces/";
    if (!std::filesystem::exists(dir + "neutral.ply")) {
      std::cerr << "bench_multires: " << dir << " absent, nothing to measure\n";
      return false;
    }
    const Shape neutral = LoadShape(dir + "neutral.ply");
    scene->base = neutral.topology;
    scene->base_shapes = {neutral.positions, LoadCompatiblePositions(dir + "smile.ply", neutral.topology)};
    scene->material = Material{1.0, 1.0, 1.0 / 3.0};
    return true;
  }
  throw Error("bench_multires: unknown scene " + name);
}

}  // namespace
}  // namespace shellspace

int main(int argc, char** argv) {
  using namespace shellspace;
  if (argc > 1 && std::string(argv[1]) == "--header") {
    std::printf("scene,vertices,K,levels,hierarchy,seconds,iterations,coarse_iterations,el_residual,tolerance,converged,"
                "path_energy,peak_mb,per_level\n");
    return 0;
  }
  if (argc < 5) {
    std::cerr << "usage: bench_multires plate|faces ROUNDS K LEVELS [built|subdivision] [local|global|none] | --header\n";
    return 2;
  }
  const std::string name = argv[1];
  const int rounds = std::atoi(argv[2]), K = std::atoi(argv[3]), levels = std::atoi(argv[4]);
  const std::string hierarchy_name = argc > 5 ? argv[5] : "built";
  const std::string transfer_name = argc > 6 ? argv[6] : "local";
  const internal::DetailTransfer transfer = transfer_name == "none"     ? internal::DetailTransfer::kNone
                                            : transfer_name == "global" ? internal::DetailTransfer::kGlobal
                                                                        : internal::DetailTransfer::kLocalFrames;
  Scene scene;
  if (!LoadScene(name, &scene)) return 0;
  if (levels < 1 || (hierarchy_name != "built" && levels > rounds + 1)) {
    std::cerr << "bench_multires: LEVELS must be 1 .. ROUNDS + 1 for the subdivision hierarchy\n";
    return 2;
  }
  // Level j of the hierarchy is the base subdivided rounds - j times; subdivision keeps
  // the coarser vertices' indices, so each level's vertices are the first rows of the
  // finer one's.
  std::vector<Topology> topologies;
  for (int j = 0; j < levels && hierarchy_name != "built"; ++j) topologies.push_back(SubdivideMidpoint(scene.base, {}, rounds - j).topology);
  const SubdividedShapes fine = SubdivideMidpoint(scene.base, scene.base_shapes, rounds);
  std::vector<Positions> shapes = fine.shapes;
  if (name == "plate") shapes.push_back(BendPlate(shapes[0], M_PI / 2, M_PI / 6));
  const Positions& a = shapes.front();
  const Positions& b = shapes.back();
  InterpolationOptions options;
  if (name == "faces") options.fixed.mask = VertexMask(BoundaryVertices(fine.topology, 6137), fine.topology.num_vertices);
  options.progress = [](const std::string& line) { std::cerr << line << "\n"; };
  InterpolationReport r;
  if (levels == 1 || hierarchy_name == "built") {
    options.levels = levels;
    Interpolate(fine.topology, a, b, K, scene.material, options, &r);
  } else {
    MeshHierarchy hierarchy;
    for (int j = 0; j < levels; ++j) {
      MeshLevel level;
      level.topology = topologies[j];
      const int n = level.topology.num_vertices;
      for (int i = 0; i < n; ++i) level.fine_vertex.push_back(i);
      level.shapes = {a.topRows(n), b.topRows(n)};
      if (!options.fixed.mask.empty()) level.fixed.mask.assign(options.fixed.mask.begin(), options.fixed.mask.begin() + n);
      level.from_subdivision = j > 0;
      hierarchy.levels.push_back(std::move(level));
    }
    internal::InterpolateOnHierarchy(hierarchy, K, scene.material, options, &r, transfer);
  }
  const std::string label = levels == 1 ? "-" : hierarchy_name == "built" ? "built" : "subdivision-" + transfer_name;
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::string per_level;
  for (const InterpolationReport::Level& level : r.levels) {
    char cell[96];
    std::snprintf(cell, sizeof(cell), "%s%d:%d+%d:%.2f:%.1e", per_level.empty() ? "" : " ", level.vertices,
                  level.iterations, level.coarse_iterations, level.seconds, level.initial_el_residual);
    per_level += cell;
  }
  std::printf("%s,%d,%d,%d,%s,%.2f,%d,%d,%.3e,%.3e,%d,%.9g,%.0f,%s\n", name.c_str(), fine.topology.num_vertices, K,
              levels, label.c_str(), r.seconds, r.iterations, r.coarse_iterations,
              r.el_residual, r.tolerance, r.converged, r.path_energy, usage.ru_maxrss / 1024.0, per_level.c_str());
  return 0;
}
