// The reduced model against the full one on the faces of ../shared/data/faces
// (neutral -> smile, 7118 vertices) with about 90% of the vertices fixed: only the
// mouth region moves (the vertices within 20 edges of vertex 6393, near the mouth
// corner where the smile moves the face most; 798 vertices). Fixed vertices are held
// at their linear blend. Each model is solved in its own process so that the peak
// memory is that solve's:
//
//   bench_scene                     runs both and prints a table (and the ratios)
//   bench_scene reduced|full [K [ETA [SOLVER]]]  one solve, one CSV row
//
// Defaults K = 4, ETA = 1/3 (the faces geodesic of docs/performance.md),
// SOLVER newton (or ceres). Skips with a message when the faces are absent.
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "shellspace/interpolation.h"
#include "shellspace/shape.h"

namespace {

constexpr int kMouthVertex = 6393;
constexpr int kRings = 20;

// The vertices within n edges of v.
std::vector<bool> Ring(const shellspace::Topology& t, int v, int n) {
  std::vector<std::vector<int>> adjacent(t.num_vertices);
  for (const auto& [a, b] : t.edges) adjacent[a].push_back(b), adjacent[b].push_back(a);
  std::vector<bool> in(t.num_vertices, false);
  std::vector<int> frontier = {v};
  in[v] = true;
  for (int d = 0; d < n; ++d) {
    std::vector<int> next;
    for (int u : frontier)
      for (int w : adjacent[u])
        if (!in[w]) in[w] = true, next.push_back(w);
    frontier = std::move(next);
  }
  return in;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace shellspace;
  const std::string dir = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces/";
  if (!std::filesystem::exists(dir + "neutral.ply")) {
    std::cerr << "bench_scene: " << dir << " absent, nothing to measure\n";
    return 0;
  }
  if (argc < 2) {
    const std::string self = argv[0];
    std::printf("model,K,eta,solver,seconds,peak_mb,iterations,path_energy,el_residual,variables,vertices,"
                "membrane_blocks,bending_blocks,full_vertices,full_membrane_blocks,t_derivatives,t_linear\n");
    std::fflush(stdout);
    for (const char* model : {"reduced", "full"})
      if (std::system((self + " " + model + " 2> /dev/null").c_str()) != 0) return 1;
    return 0;
  }
  const std::string model = argv[1];
  const int K = argc > 2 ? std::atoi(argv[2]) : 4;
  const double eta = argc > 3 ? std::atof(argv[3]) : 1.0 / 3.0;
  const std::string solver = argc > 4 ? argv[4] : "newton";
  const Shape shape = LoadShape(dir + "neutral.ply");
  const Positions smile = LoadCompatiblePositions(dir + "smile.ply", shape.topology);
  const std::vector<bool> free = Ring(shape.topology, kMouthVertex, kRings);
  InterpolationOptions options;
  options.fixed.mask.resize(free.size());
  for (size_t v = 0; v < free.size(); ++v) options.fixed.mask[v] = !free[v];
  options.reduce_model = model != "full";
  options.solver = solver == "ceres" ? InterpolationSolver::kCeresTrustRegion : InterpolationSolver::kNewton;
  options.progress = [](const std::string& line) { std::cerr << line << "\n"; };
  InterpolationReport r;
  Interpolate(shape.topology, shape.positions, smile, K, Material{1.0, 1.0, eta}, options, &r);
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("%s,%d,%.6g,%s,%.3f,%.1f,%d,%.12g,%.3g,%lld,%lld,%lld,%lld,%lld,%lld,%.3f,%.3f\n", model.c_str(), K, eta,
              solver.c_str(), r.seconds, usage.ru_maxrss / 1024.0, r.iterations, r.path_energy, r.el_residual,
              r.modelled.variables, r.modelled.vertices, r.modelled.membrane_blocks, r.modelled.bending_blocks,
              r.full.vertices, r.full.membrane_blocks, r.seconds_derivatives, r.seconds_linear_solves);
  return r.converged ? 0 : 3;
}
