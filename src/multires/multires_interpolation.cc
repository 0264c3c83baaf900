#include "multires/multires_interpolation.h"

#include <algorithm>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>

#include "calculus/geodesic_options.h"
#include "calculus/interpolation_cache.h"
#include "core/parallel.h"

namespace shellspace {
namespace internal {
Path InterpolateOnHierarchy(MeshHierarchy hierarchy, int num_steps, const Material& material,
                            const InterpolationOptions& options, InterpolationReport* report,
                            DetailTransfer transfer) {
  const Clock::time_point start = Clock::now();
  const int num_levels = static_cast<int>(hierarchy.levels.size());
  if (num_levels < 1) throw Error("interpolation: the mesh hierarchy has no level");
  for (const MeshLevel& level : hierarchy.levels)
    if (level.shapes.size() < 2) throw Error("interpolation: every hierarchy level needs the shapes A and B");
  if (!options.initial_guess.empty()) throw Error("interpolation: a multiresolution solve takes no initial guess");
  std::vector<InterpolationReport::Level> levels(num_levels);
  InterpolationReport fine_report;
  double seconds_derivatives = 0.0, seconds_linear_solves = 0.0, seconds_line_search = 0.0;
  int coarse_iterations = 0;
  Path path;
  for (int l = num_levels - 1; l >= 0; --l) {
    const Clock::time_point level_start = Clock::now();
    const MeshLevel& level = hierarchy.levels[l];
    const Positions& a = level.shapes[0];
    const Positions& b = level.shapes[1];
    InterpolationOptions local = options;
    local.levels = 1;
    local.fixed = level.fixed;
    local.time_limit_seconds = TimeLeft(options, start);
    if (l > 0) {
      local.relative_tolerance = std::max(options.relative_tolerance, kCoarseLevelRelativeTolerance);
      local.continue_to_rounding_floor = false;
    }
    if (l + 1 < num_levels) {
      {
        const Prolongation prolongation(level.topology, hierarchy.levels[l + 1], a);
        local.initial_guess = ProlongPath(prolongation, path, a, b, transfer);
      }
      hierarchy.levels[l + 1] = MeshLevel();
      Path().swap(path);
    }
    if (options.progress) {
      char line[160];
      std::snprintf(line, sizeof(line), "multiresolution: level %d of %d, %d vertices%s", num_levels - l, num_levels,
                    level.topology.num_vertices, l + 1 < num_levels ? ", from the prolonged coarser geodesic" : "");
      options.progress(line);
    }
    InterpolationReport r;
    path = Interpolate(level.topology, a, b, num_steps, material, std::move(local), &r, nullptr);
    InterpolationReport::Level& entry = levels[l];
    entry.vertices = level.topology.num_vertices;
    entry.iterations = r.iterations;
    entry.coarse_iterations = r.coarse_iterations;
    entry.initial_el_residual = r.initial_el_residual;
    entry.el_residual = r.el_residual;
    entry.tolerance = r.tolerance;
    entry.converged = r.converged;
    entry.seconds = SecondsSince(level_start);
    seconds_derivatives += r.seconds_derivatives;
    seconds_linear_solves += r.seconds_linear_solves;
    seconds_line_search += r.seconds_line_search;
    if (l > 0) coarse_iterations += r.iterations + r.coarse_iterations;
    if (l == 0) fine_report = std::move(r);
  }
  if (report) {
    *report = std::move(fine_report);
    report->coarse_iterations += coarse_iterations;
    report->seconds_derivatives = seconds_derivatives;
    report->seconds_linear_solves = seconds_linear_solves;
    report->seconds_line_search = seconds_line_search;
    report->levels = std::move(levels);
    report->seconds = SecondsSince(start);
  }
  return path;
}

}  // namespace internal
}  // namespace shellspace
