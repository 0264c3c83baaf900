// Cost of building a mesh hierarchy (BuildMeshHierarchy, one coarser level): the
// simultaneous decimation of 2 or 5 shapes of about 100k vertices to a quarter, on a
// generated plate (MakePlate(158, 158) subdivided once, 100,489 vertices; flat, bent,
// twisted, rolled and bumped) and on the faces of ../shared/data/faces subdivided twice
// (112,694 vertices; neutral, smile, disgust, surprise and the mean of smile and
// disgust) where present; and the detection of the exact levels of the plate (flat and
// bent) subdivided twice (400,689 vertices, 2 levels below the input).
//
//   build/bench/bench_hierarchy [--benchmark_filter=...]
#include <string>
#include <vector>

#include <benchmark/benchmark.h>

#include "faces.h"
#include "shellspace/mesh_hierarchy.h"
#include "shellspace/procedural.h"
#include "shellspace/subdivision.h"

namespace shellspace {
namespace {

SubdividedShapes Plate(int subdivisions) {
  const TriangleMesh plate = MakePlate(158, 158);
  const Topology topology = Topology::FromFaces(plate.faces, static_cast<int>(plate.vertices.rows()));
  return SubdivideMidpoint(topology, {plate.vertices}, subdivisions);
}

void Run(benchmark::State& state, const Topology& topology, const std::vector<Positions>& shapes,
         const HierarchyOptions& options) {
  int coarse = 0, levels = 0;
  for (auto _ : state) {
    const MeshHierarchy h = BuildMeshHierarchy(topology, shapes, FixedVertices(), options);
    coarse = h.levels.back().topology.num_vertices;
    levels = static_cast<int>(h.levels.size());
    benchmark::DoNotOptimize(coarse);
  }
  state.counters["vertices"] = topology.num_vertices;
  state.counters["coarse_vertices"] = coarse;
  state.counters["levels"] = levels;
  state.counters["shapes"] = static_cast<double>(shapes.size());
}

HierarchyOptions Decimation() {
  HierarchyOptions options;
  options.detect_subdivision = false;
  return options;
}

void BM_DecimatePlate(benchmark::State& state) {
  const SubdividedShapes plate = Plate(1);
  const Positions& flat = plate.shapes[0];
  std::vector<Positions> shapes{flat, BendPlate(flat, 1.0, 0.3), TwistPlate(flat, 1.0), RollPlate(flat, 2.0),
                                AddBump(flat, 0.2, 0.15)};
  shapes.resize(state.range(0));
  Run(state, plate.topology, shapes, Decimation());
}

void BM_DecimateFaces(benchmark::State& state) {
  const BenchFaces& faces = LoadFaces();
  if (!faces.present) {
    state.SkipWithError("../shared/data/faces is absent");
    return;
  }
  std::vector<Positions> shapes = faces.shapes;
  shapes.push_back(0.5 * (faces.shapes[1] + faces.shapes[2]));
  shapes.resize(state.range(0));
  const SubdividedShapes fine = SubdivideMidpoint(faces.topology, shapes, 2);
  Run(state, fine.topology, fine.shapes, Decimation());
}

void BM_ExactLevelsPlate(benchmark::State& state) {
  // The plate and its bent shape subdivided together: the midpoints are exact.
  const TriangleMesh plate = MakePlate(158, 158);
  const Topology topology = Topology::FromFaces(plate.faces, static_cast<int>(plate.vertices.rows()));
  const SubdividedShapes fine =
      SubdivideMidpoint(topology, {plate.vertices, BendPlate(plate.vertices, 1.0, 0.3)}, 2);
  HierarchyOptions options;
  options.num_levels = 3;
  Run(state, fine.topology, fine.shapes, options);
}

BENCHMARK(BM_DecimatePlate)->Arg(2)->Arg(5)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_DecimateFaces)->Arg(2)->Arg(5)->Unit(benchmark::kSecond)->Iterations(1);
BENCHMARK(BM_ExactLevelsPlate)->Unit(benchmark::kSecond)->Iterations(1);

}  // namespace
}  // namespace shellspace

BENCHMARK_MAIN();
