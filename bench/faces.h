// The four faces of ../shared/data/faces (neutral, smile, disgust, surprise; 7118
// vertices, one connectivity) that the collection benchmarks run on, with their outer
// boundary loop (the loop through vertex 6137, 145 vertices) as the fixed-vertex mask.
#ifndef SHELLSPACE_BENCH_FACES_H_
#define SHELLSPACE_BENCH_FACES_H_

#include <fstream>
#include <string>
#include <vector>

#include "shellspace/shape.h"
#include "shellspace/vertex_selection.h"

namespace shellspace {

struct BenchFaces {
  Topology topology;
  std::vector<Positions> shapes;  // neutral, smile, disgust, surprise
  std::vector<bool> boundary;
  bool present = false;  // false: the folder is absent, nothing else is set
};

// Loaded once per process (the benchmark binaries define SHELLSPACE_SHARED_DATA_DIR).
inline const BenchFaces& LoadFaces() {
  static const BenchFaces faces = [] {
    BenchFaces f;
    const std::string dir = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces/";
    if (!std::ifstream(dir + "neutral.ply")) return f;
    Shape neutral = LoadShape(dir + "neutral.ply");
    f.topology = std::move(neutral.topology);
    f.shapes.push_back(std::move(neutral.positions));
    for (const char* name : {"smile", "disgust", "surprise"})
      f.shapes.push_back(LoadCompatiblePositions(dir + name + ".ply", f.topology));
    f.boundary = VertexMask(BoundaryVertices(f.topology, 6137), f.topology.num_vertices);
    f.present = true;
    return f;
  }();
  return faces;
}

}  // namespace shellspace

#endif  // SHELLSPACE_BENCH_FACES_H_
