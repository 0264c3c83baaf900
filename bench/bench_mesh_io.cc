// Cost of reading a mesh (ReadMesh): the ~7000-vertex ASCII PLY face of
// ../shared/data/faces when present, and the shipped OBJ sphere (642 vertices).
//
//   build/bench/bench_mesh_io [--benchmark_filter=...]
#include <filesystem>
#include <string>

#include <benchmark/benchmark.h>

#include "shellspace/mesh_io.h"

namespace shellspace {
namespace {

void ReadMeshBenchmark(benchmark::State& state, const std::string& path) {
  if (!std::filesystem::exists(path)) {
    state.SkipWithError((path + " is absent").c_str());
    return;
  }
  Eigen::Index vertices = 0;
  for (auto _ : state) {
    const MeshData mesh = ReadMesh(path);
    vertices = mesh.vertices.rows();
    benchmark::DoNotOptimize(vertices);
  }
  state.counters["vertices"] = static_cast<double>(vertices);
}

void BM_ReadMeshFacePly(benchmark::State& state) {
  ReadMeshBenchmark(state, std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces/neutral.ply");
}
void BM_ReadMeshSphereObj(benchmark::State& state) {
  ReadMeshBenchmark(state, std::string(SHELLSPACE_DATA_DIR) + "/sphere.obj");
}

BENCHMARK(BM_ReadMeshFacePly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReadMeshSphereObj)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace shellspace

BENCHMARK_MAIN();
