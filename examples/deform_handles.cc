// Shell-regularized deformation with handles.
//
// A few handle vertices of a mesh are given target positions; the rest of the mesh
// follows by minimizing, in one Ceres problem,
//     W[rest, x]  +  1/2 sum_h w |x_h - target_h|^2
// over the deformed positions x: shellspace's elastic shell energy from the rest shape
// (membrane + eta bending, embedding.h) plus this program's own soft handle residuals.
// The handles: the three vertices nearest to (0, 0), (0, 0.5), (0, 1) of the mesh's
// bounding box (scaled to its extent) stay where they are, the three nearest to
// (1, 0), (1, 0.5), (1, 1) are moved inwards by `pull` and to the heights +lift, 0,
// -lift (fractions of the x-extent): the far edge is turned about its midpoint, which
// twists a flat plate (bending and stretching).
//
//   example_deform_handles MESH [--bending-weight ETA] [--handle-weight W]
//                          [--lift L] [--pull P] [--max-handle-error E] [--out FILE]
//
// Prints the handle errors, the energy split and the solver summary; exits 0 if Ceres
// converged and every handle is within E (default 2e-3, in the mesh's length units)
// of its target, 1 otherwise (2 on bad arguments or input).
#include <algorithm>
#include <array>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "shellspace/embedding.h"
#include "shellspace/mesh_io.h"
#include "shellspace/shape.h"

namespace {

// The user's own term: sqrt(w) (x - target), 3 residuals on one vertex block.
struct HandleResidual {
  HandleResidual(const Eigen::Vector3d& target, double weight) : target(target), scale(std::sqrt(weight)) {}
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int c = 0; c < 3; ++c) r[c] = T(scale) * (x[c] - T(target[c]));
    return true;
  }
  Eigen::Vector3d target;
  double scale;
};

int NearestVertex(const shellspace::Positions& x, const Eigen::Vector3d& p) {
  int best = 0;
  for (int v = 1; v < x.rows(); ++v)
    if ((x.row(v).transpose() - p).squaredNorm() < (x.row(best).transpose() - p).squaredNorm()) best = v;
  return best;
}

struct Arguments {
  std::string mesh, out;
  double bending_weight = 1e-3, handle_weight = 1e4, lift = 0.3, pull = 0.05, max_handle_error = 2e-3;
};

Arguments Parse(int argc, char** argv) {
  Arguments a;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw shellspace::Error(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--bending-weight") a.bending_weight = std::stod(value());
    else if (arg == "--handle-weight") a.handle_weight = std::stod(value());
    else if (arg == "--lift") a.lift = std::stod(value());
    else if (arg == "--pull") a.pull = std::stod(value());
    else if (arg == "--max-handle-error") a.max_handle_error = std::stod(value());
    else if (arg == "--out") a.out = value();
    else if (!arg.empty() && arg[0] != '-' && a.mesh.empty()) a.mesh = arg;
    else throw shellspace::Error("unknown argument " + arg);
  }
  if (a.mesh.empty()) throw shellspace::Error("usage: example_deform_handles MESH [options]");
  return a;
}

int Run(const Arguments& args) {
  const shellspace::Shape rest = shellspace::LoadShape(args.mesh);
  const Eigen::Vector3d lo = rest.positions.colwise().minCoeff(), hi = rest.positions.colwise().maxCoeff();
  const Eigen::Vector3d extent = hi - lo;
  // Handles and their targets.
  std::vector<int> handles;
  std::vector<Eigen::Vector3d> targets;
  for (double y : {0.0, 0.5, 1.0}) {
    for (double x : {0.0, 1.0}) {
      const int v = NearestVertex(rest.positions, lo + Eigen::Vector3d(x * extent.x(), y * extent.y(), 0.0));
      Eigen::Vector3d target = rest.positions.row(v).transpose();
      if (x == 1.0) target += extent.x() * Eigen::Vector3d(-args.pull, 0.0, args.lift * (1.0 - 2.0 * y));
      handles.push_back(v);
      targets.push_back(target);
    }
  }

  // The deformed shape: one contiguous array of 3m doubles, starting at the rest shape.
  shellspace::Positions x = rest.positions;
  shellspace::Positions rest_copy = rest.positions;  // data: read while adding the terms
  ceres::Problem problem;
  for (size_t h = 0; h < handles.size(); ++h) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<HandleResidual, 3, 3>(
                                 new HandleResidual(targets[h], args.handle_weight)),
                             nullptr, x.data() + 3 * handles[h]);
  }
  shellspace::ElasticTermsOptions shell;
  shell.variables = shellspace::ShapeVariables::kDeformed;  // W[rest, x], rest is data
  const shellspace::Material material{1.0, 1.0, args.bending_weight};
  const shellspace::ElasticTerms terms =
      shellspace::AddElasticTerms(&problem, rest.topology, rest_copy.data(), x.data(), material, shell);

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.max_num_iterations = 500;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);

  double max_error = 0.0;
  for (size_t h = 0; h < handles.size(); ++h) {
    const double error = (x.row(handles[h]).transpose() - targets[h]).norm();
    max_error = std::max(max_error, error);
    std::printf("handle %3d: target (%.4f, %.4f, %.4f), error %.3e\n", handles[h], targets[h].x(), targets[h].y(),
                targets[h].z(), error);
  }
  const shellspace::EnergySplit w = shellspace::EvaluateElasticTerms(problem, terms).energy;
  const double mean_motion = (x - rest.positions).rowwise().norm().mean();
  std::printf("W[rest, x] = %.6e (membrane %.6e, bending %.6e); mean vertex motion %.4f\n", w.total, w.membrane,
              w.bending, mean_motion);
  std::printf("ceres: %s, %d iterations, %.3f s\n", summary.termination_type == ceres::CONVERGENCE ? "converged"
                                                                                                 : "NOT converged",
              static_cast<int>(summary.iterations.size()) - 1, summary.total_time_in_seconds);
  std::printf("max handle error %.3e (tolerance %.3e)\n", max_error, args.max_handle_error);
  if (!args.out.empty()) shellspace::WriteMesh(args.out, x, rest.topology.faces);
  const bool ok = summary.termination_type == ceres::CONVERGENCE && std::isfinite(w.total) &&
                  max_error <= args.max_handle_error;
  std::printf("%s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(Parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_deform_handles: %s\n", e.what());
    return 2;
  }
}
