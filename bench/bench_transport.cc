// Paper Fig. 1 on the faces of ../shared/data/faces: transport the disgust variation of
// the neutral face along the N-step discrete geodesic neutral -> smile (K = 4, eta = 1/3,
// the outer boundary loop fixed), by Schild's ladder (transport.h). Prints the time of
// the base geodesic, of every parallelogram and in total, peak memory and the energies of
// the transported result. Skips (exit 0) when the faces are absent.
//
// Usage: bench_transport [N = 4] [epsilon = 1] [--no-warm-start] [--preview | --reference]
// (--preview, --reference: the accuracy presets of accuracy.h for the base geodesic and
// the transport)
#include <sys/resource.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>

#include "shellspace/accuracy.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/shape.h"
#include "shellspace/transport.h"
#include "shellspace/vertex_selection.h"

using namespace shellspace;

int main(int argc, char** argv) {
  const std::string dir = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces/";
  if (!std::ifstream(dir + "neutral.ply")) {
    std::printf("skipped: the faces are not in %s\n", dir.c_str());
    return 0;
  }
  int num_rungs = 4;
  double epsilon = 1.0;
  TransportOptions options;
  options.num_steps = 4;
  options.epsilon = 1.0;
  // Positional N and epsilon, then the flags; anything else (a Google Benchmark flag
  // among them: this is a plain program) is a usage error.
  int positional = 0;
  for (int i = 1; i < argc; ++i) {
    char* end = nullptr;
    if (std::strcmp(argv[i], "--no-warm-start") == 0) {
      options.warm_start = false;
    } else if (std::strcmp(argv[i], "--preview") == 0) {
      ApplyAccuracy(Accuracy::kPreview, &options);
    } else if (std::strcmp(argv[i], "--reference") == 0) {
      ApplyAccuracy(Accuracy::kReference, &options);
    } else if (positional == 0 && (num_rungs = static_cast<int>(std::strtol(argv[i], &end, 10))) >= 1 && *end == 0) {
      ++positional;
    } else if (positional == 1 && (epsilon = std::strtod(argv[i], &end)) > 0 && *end == 0) {
      options.epsilon = epsilon;
      ++positional;
    } else {
      std::fprintf(stderr, "usage: bench_transport [N >= 1] [epsilon > 0] [--no-warm-start] [--preview | --reference]\n");
      return 2;
    }
  }
  const auto start = std::chrono::steady_clock::now();
  const Shape neutral = LoadShape(dir + "neutral.ply");
  const Positions smile = LoadCompatiblePositions(dir + "smile.ply", neutral.topology);
  const Positions disgust = LoadCompatiblePositions(dir + "disgust.ply", neutral.topology);
  const Material material{1.0, 1.0, 1.0 / 3.0};
  options.fixed.mask = VertexMask(BoundaryVertices(neutral.topology, 6137), neutral.topology.num_vertices);
  options.progress = [](const std::string& line) { std::printf("  %s\n", line.c_str()); };
  const auto loaded = std::chrono::steady_clock::now();
  InterpolationReport base_report;
  const Path base = Geodesic(neutral.topology, neutral.positions, smile, num_rungs, material, options, &base_report);
  std::printf("base geodesic neutral -> smile, N = %d: %.2f s, E %.10g, %s\n", num_rungs, base_report.seconds,
              base_report.path_energy, base_report.message.c_str());
  const TransportResult r = Transport(neutral.topology, base, disgust, material, options);
  const double total = std::chrono::duration<double>(std::chrono::steady_clock::now() - loaded).count();
  for (size_t n = 0; n < r.rungs.size(); ++n) {
    const ParallelogramReport& p = r.rungs[n];
    double extrapolation = 0.0;
    for (const ExtrapolationReport& e : p.extrapolation) extrapolation += e.seconds;
    std::printf("parallelogram %zu: %.2f s (diagonal %.2f s / %d it, half %.2f s / %d it, extrapolation %.2f s)%s\n",
                n + 1, p.seconds, p.diagonal.seconds, p.diagonal.iterations + p.diagonal.coarse_iterations,
                p.half.seconds, p.half.iterations + p.half.coarse_iterations, extrapolation,
                p.converged ? "" : " NOT CONVERGED");
    for (const InterpolationReport* g : {&p.diagonal, &p.half})
      std::printf("  %-8s derivatives %.2f s, linear solves %.2f s, line search %.2f s, other %.2f s\n",
                  g == &p.diagonal ? "diagonal" : "half", g->seconds_derivatives, g->seconds_linear_solves,
                  g->seconds_line_search,
                  g->seconds - g->seconds_derivatives - g->seconds_linear_solves - g->seconds_line_search);
  }
  const EnergySplit variation = ElasticEnergy(neutral.topology, neutral.positions, disgust, material);
  const EnergySplit transported = ElasticEnergy(neutral.topology, smile, r.shape, material);
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("K = 4, eta = 1/3, eps = %g, N = %d, %d vertices (%zu fixed), warm start %s\n", r.epsilon,
              num_rungs, neutral.topology.num_vertices, BoundaryVertices(neutral.topology, 6137).size(),
              options.warm_start ? "on" : "off");
  std::printf("transport %.2f s (%.2f s per parallelogram), total with the base geodesic %.2f s (loading %.2f s more)\n",
              r.seconds, r.seconds / std::max(1, num_rungs), total,
              std::chrono::duration<double>(loaded - start).count());
  std::printf("W[neutral, disgust]     membrane %.10g bending %.10g total %.10g\n", variation.membrane,
              variation.bending, variation.total);
  std::printf("W[smile, transported]   membrane %.10g bending %.10g total %.10g\n", transported.membrane,
              transported.bending, transported.total);
  std::printf("peak memory %.0f MB; %s\n", usage.ru_maxrss / 1024.0, r.message.c_str());
  return r.converged && base_report.converged ? 0 : 3;
}
