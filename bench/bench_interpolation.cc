// One geodesic on the faces of ../shared/data/faces (neutral -> smile, 7118 vertices),
// timed as a whole solve: prints one CSV row (header with --header). Run one
// configuration per process so that the peak memory is the solve's.
//
//   bench_interpolation K ETA MASK SOLVER [LINEAR_SOLVER] [COARSE_TO_FINE] [CONTINUATION]
//     MASK: 1 fixes the outer boundary loop (the loop through vertex 6137, 145
//     vertices), 0 fixes nothing; SOLVER: newton | ceres; LINEAR_SOLVER: pcg |
//     cholesky; COARSE_TO_FINE: 1 | 0.
// scripts/performance.sh runs the configurations of docs/performance.md.
#include <sys/resource.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>

#include "shellspace/interpolation.h"
#include "shellspace/shape.h"
#include "shellspace/vertex_selection.h"

int main(int argc, char** argv) {
  using namespace shellspace;
  if (argc > 1 && std::string(argv[1]) == "--header") {
    std::printf("K,eta,mask,solver,linear_solver,coarse_to_fine,continuation,seconds,iterations,coarse_iterations,"
                "el_residual,converged,path_energy,peak_mb,t_derivatives,t_linear,t_line_search,dissipation\n");
    return 0;
  }
  if (argc < 5) {
    std::cerr << "usage: bench_interpolation K ETA MASK SOLVER [LINEAR_SOLVER] [COARSE_TO_FINE] | --header\n";
    return 2;
  }
  const std::string dir = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces/";
  if (!std::filesystem::exists(dir + "neutral.ply")) {
    std::cerr << "bench_interpolation: " << dir << " absent, nothing to measure\n";
    return 0;
  }
  const int K = std::atoi(argv[1]);
  const double eta = std::atof(argv[2]);
  const bool mask = std::atoi(argv[3]) != 0;
  const std::string solver = argv[4];
  const std::string linear = argc > 5 ? argv[5] : "pcg";
  const bool coarse_to_fine = argc > 6 ? std::atoi(argv[6]) != 0 : true;
  const int continuation = argc > 7 ? std::atoi(argv[7]) : InterpolationOptions().continuation_levels;
  const Shape shape = LoadShape(dir + "neutral.ply");
  const Positions smile = LoadCompatiblePositions(dir + "smile.ply", shape.topology);
  InterpolationOptions options;
  if (mask) options.fixed.mask = VertexMask(BoundaryVertices(shape.topology, 6137), shape.topology.num_vertices);
  options.solver = solver == "ceres" ? InterpolationSolver::kCeresTrustRegion : InterpolationSolver::kNewton;
  options.linear_solver = linear == "cholesky" ? NewtonLinearSolver::kCholesky : NewtonLinearSolver::kBlockPcg;
  options.coarse_to_fine = coarse_to_fine;
  options.continuation_levels = continuation;
  options.progress = [](const std::string& line) { std::cerr << line << "\n"; };
  InterpolationReport r;
  Interpolate(shape.topology, shape.positions, smile, K, Material{1.0, 1.0, eta}, options, &r);
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::string dissipation;
  for (const EnergySplit& w : r.steps) {
    char cell[64];
    std::snprintf(cell, sizeof(cell), "%s%.4f+%.4f", dissipation.empty() ? "" : " ", K * K * w.membrane, K * K * w.bending);
    dissipation += cell;
  }
  std::printf("%d,%.6g,%d,%s,%s,%d,%d,%.2f,%d,%d,%.3e,%d,%.7f,%.0f,%.2f,%.2f,%.2f,%s\n", K, eta, mask, solver.c_str(),
              linear.c_str(), coarse_to_fine, continuation, r.seconds, r.iterations, r.coarse_iterations, r.el_residual, r.converged,
              r.path_energy, usage.ru_maxrss / 1024.0, r.seconds_derivatives, r.seconds_linear_solves,
              r.seconds_line_search, dissipation.c_str());
  return 0;
}
