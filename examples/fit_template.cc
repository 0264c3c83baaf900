// Fitting a template to target points, with an elastic-shell prior, in a user's own
// Ceres pipeline.
//
// The target is a point cloud sampled from a deformed version of the template (a
// "scan" with known correspondences: each point lies at barycentric coordinates b in a
// face of the template), with a hole (a disk with no samples) and a fraction of
// outliers. The fit minimizes over the template's positions x
//     sum_i huber(|b_i . x(face_i) - p_i|^2)  +  w_prior W[template, x]
// in one ceres::Problem: the data terms are this program's own residuals under Ceres'
// HuberLoss, the prior is shellspace's shell energy (embedding.h) under a
// LossFunctionWrapper, which the program reweights between two solves (a stiff prior
// for the first solve, a softer one for the second) without rebuilding the problem.
// The hole is filled by the prior alone. The same fit without the robust loss is
// solved as well, to show what the outliers do to plain least squares.
//
//   example_fit_template TEMPLATE DEFORMED [--samples-per-face N] [--outliers FRACTION]
//                        [--bending-weight ETA] [--prior-weights W1,W2,...] [--max-error E]
//
// --prior-weights: the prior's weight in each solve (default 10,1); a prior much
// softer than 1 lets boundary vertices, which few points constrain, drift.
// DEFORMED must share TEMPLATE's connectivity; it is only used to make the target
// points and to measure the result: the max vertex distance between the fit and
// DEFORMED. Exits 0 if both robust solves converged and that distance is within E
// (default 1e-2, in the mesh's length units), 1 otherwise (2 on bad input).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <exception>
#include <random>
#include <string>
#include <vector>

#include <ceres/ceres.h>

#include "shellspace/embedding.h"
#include "shellspace/shape.h"

namespace {

// One target point p at barycentric coordinates b of face (a, b, c): the user's
// residual b0 x_a + b1 x_b + b2 x_c - p.
struct PointResidual {
  PointResidual(const Eigen::Vector3d& bary, const Eigen::Vector3d& point) : bary(bary), point(point) {}
  template <typename T>
  bool operator()(const T* xa, const T* xb, const T* xc, T* r) const {
    for (int c = 0; c < 3; ++c) r[c] = T(bary[0]) * xa[c] + T(bary[1]) * xb[c] + T(bary[2]) * xc[c] - T(point[c]);
    return true;
  }
  Eigen::Vector3d bary, point;
};

struct Sample {
  int face;
  Eigen::Vector3d bary, point;
  bool outlier;
};

struct Arguments {
  std::string template_mesh, deformed_mesh;
  int samples_per_face = 1;
  double outliers = 0.1, bending_weight = 1e-3, max_error = 1e-2;
  std::vector<double> prior_weights = {10.0, 1.0};
};

Arguments Parse(int argc, char** argv) {
  Arguments a;
  std::vector<std::string> positional;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) throw shellspace::Error(arg + " needs a value");
      return argv[++i];
    };
    if (arg == "--samples-per-face") a.samples_per_face = std::stoi(value());
    else if (arg == "--outliers") a.outliers = std::stod(value());
    else if (arg == "--bending-weight") a.bending_weight = std::stod(value());
    else if (arg == "--max-error") a.max_error = std::stod(value());
    else if (arg == "--prior-weights") {
      a.prior_weights.clear();
      const std::string list = value();
      for (size_t start = 0; start <= list.size();) {
        const size_t comma = std::min(list.find(',', start), list.size());
        a.prior_weights.push_back(std::stod(list.substr(start, comma - start)));
        start = comma + 1;
      }
    }
    else if (!arg.empty() && arg[0] != '-') positional.push_back(arg);
    else throw shellspace::Error("unknown argument " + arg);
  }
  if (positional.size() != 2) throw shellspace::Error("usage: example_fit_template TEMPLATE DEFORMED [options]");
  a.template_mesh = positional[0];
  a.deformed_mesh = positional[1];
  if (a.samples_per_face < 1 || !(a.outliers >= 0.0 && a.outliers < 1.0))
    throw shellspace::Error("--samples-per-face must be >= 1 and --outliers in [0, 1)");
  return a;
}

// Samples of `deformed`: random points in every face whose template centroid is
// outside the hole, a fraction of them moved far off the surface.
std::vector<Sample> MakeTargets(const shellspace::Shape& shape, const shellspace::Positions& deformed,
                                const Arguments& args, const Eigen::Vector3d& hole_center, double hole_radius,
                                double outlier_distance) {
  std::mt19937 rng(12345);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Sample> samples;
  const shellspace::Faces& faces = shape.topology.faces;
  for (int f = 0; f < faces.rows(); ++f) {
    const Eigen::Vector3d centroid = (shape.positions.row(faces(f, 0)) + shape.positions.row(faces(f, 1)) +
                                      shape.positions.row(faces(f, 2))).transpose() / 3.0;
    if ((centroid - hole_center).norm() < hole_radius) continue;
    for (int s = 0; s < args.samples_per_face; ++s) {
      double u = unit(rng), v = unit(rng);
      if (u + v > 1.0) u = 1.0 - u, v = 1.0 - v;
      Sample sample{f, Eigen::Vector3d(1.0 - u - v, u, v), Eigen::Vector3d::Zero(), false};
      for (int c = 0; c < 3; ++c) sample.point += sample.bary[c] * deformed.row(faces(f, c)).transpose();
      if (unit(rng) < args.outliers) {
        sample.outlier = true;
        sample.point += outlier_distance * Eigen::Vector3d(normal(rng), normal(rng), normal(rng)).normalized();
      }
      samples.push_back(sample);
    }
  }
  return samples;
}

struct Fit {
  shellspace::Positions x;
  bool converged = true;
  int iterations = 0;
  shellspace::EnergySplit prior;
};

// The user's pipeline: data terms with `data_loss` (nullptr: plain squares), the
// shell prior at weight prior_weights[0] for the first solve, then reweighted to each
// further entry and solved again from there.
Fit FitTemplate(const shellspace::Shape& shape, const std::vector<Sample>& samples, double huber_delta,
                const std::vector<double>& prior_weights, double bending_weight) {
  Fit fit;
  fit.x = shape.positions;                         // start at the template
  shellspace::Positions rest = shape.positions;    // the prior's undeformed shape (data)
  ceres::Problem problem;                          // owns cost and loss functions
  const shellspace::Faces& faces = shape.topology.faces;
  auto vertex = [&](int v) { return fit.x.data() + 3 * v; };
  for (const Sample& s : samples) {
    ceres::LossFunction* loss = huber_delta > 0.0 ? new ceres::HuberLoss(huber_delta) : nullptr;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<PointResidual, 3, 3, 3, 3>(new PointResidual(s.bary, s.point)),
                             loss, vertex(faces(s.face, 0)), vertex(faces(s.face, 1)), vertex(faces(s.face, 2)));
  }
  // The prior: one wrapper shared by the membrane and the bending blocks, so that
  // Reset rescales the whole term (the problem deletes it with its last block).
  auto* prior_weight = new ceres::LossFunctionWrapper(
      new ceres::ScaledLoss(nullptr, prior_weights.front(), ceres::TAKE_OWNERSHIP), ceres::TAKE_OWNERSHIP);
  shellspace::ElasticTermsOptions prior;
  prior.variables = shellspace::ShapeVariables::kDeformed;
  prior.membrane_loss = prior_weight;
  prior.bending_loss = prior_weight;
  const shellspace::ElasticTerms terms = shellspace::AddElasticTerms(
      &problem, shape.topology, rest.data(), fit.x.data(), shellspace::Material{1.0, 1.0, bending_weight}, prior);

  ceres::Solver::Options options;
  options.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
  options.max_num_iterations = 500;
  options.function_tolerance = 1e-12;
  options.gradient_tolerance = 1e-12;
  options.parameter_tolerance = 1e-12;
  for (size_t stage = 0; stage < prior_weights.size(); ++stage) {
    if (stage > 0)
      prior_weight->Reset(new ceres::ScaledLoss(nullptr, prior_weights[stage], ceres::TAKE_OWNERSHIP),
                          ceres::TAKE_OWNERSHIP);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    fit.converged = fit.converged && summary.termination_type == ceres::CONVERGENCE;
    fit.iterations += static_cast<int>(summary.iterations.size()) - 1;
    std::printf("  prior weight %.0e: %s after %d iterations, cost %.6e\n", prior_weights[stage],
                summary.termination_type == ceres::CONVERGENCE ? "converged" : "NOT converged",
                static_cast<int>(summary.iterations.size()) - 1, summary.final_cost);
  }
  fit.prior = shellspace::EvaluateElasticTerms(problem, terms).energy;
  return fit;
}

int Run(const Arguments& args) {
  const shellspace::Shape shape = shellspace::LoadShape(args.template_mesh);
  const shellspace::Positions deformed = shellspace::LoadCompatiblePositions(args.deformed_mesh, shape.topology);
  const Eigen::Vector3d lo = shape.positions.colwise().minCoeff(), hi = shape.positions.colwise().maxCoeff();
  const double size = (hi - lo).norm();
  // A hole of radius size / 8 off the centre, outliers 0.2 size off the surface; the
  // Huber threshold (0.01 size) is far below that.
  const Eigen::Vector3d hole_center = lo + 0.6 * (hi - lo);
  const std::vector<Sample> samples = MakeTargets(shape, deformed, args, hole_center, size / 8, 0.2 * size);
  const long outliers = std::count_if(samples.begin(), samples.end(), [](const Sample& s) { return s.outlier; });
  std::printf("%zu target points (%ld outliers), hole of radius %.3f\n", samples.size(), outliers, size / 8);

  auto distance = [&](const shellspace::Positions& x) { return (x - deformed).rowwise().norm().maxCoeff(); };
  auto hole_distance = [&](const shellspace::Positions& x) {
    double d = 0.0;
    for (int v = 0; v < x.rows(); ++v)
      if ((shape.positions.row(v).transpose() - hole_center).norm() < size / 8)
        d = std::max(d, (x.row(v) - deformed.row(v)).norm());
    return d;
  };
  std::printf("robust fit (HuberLoss on the data terms):\n");
  const Fit robust = FitTemplate(shape, samples, 1e-2 * size, args.prior_weights, args.bending_weight);
  std::printf("plain least squares fit:\n");
  const Fit plain = FitTemplate(shape, samples, 0.0, args.prior_weights, args.bending_weight);
  const double robust_error = distance(robust.x), plain_error = distance(plain.x);
  std::printf("max vertex distance to DEFORMED: robust %.3e, plain %.3e (tolerance %.3e)\n", robust_error,
              plain_error, args.max_error);
  std::printf("max vertex distance inside the hole (filled by the prior): robust %.3e\n", hole_distance(robust.x));
  std::printf("prior W[template, fit] = %.6e (membrane %.6e, bending %.6e)\n", robust.prior.total,
              robust.prior.membrane, robust.prior.bending);
  const bool ok = robust.converged && robust_error <= args.max_error;
  std::printf("%s\n", ok ? "OK" : "FAILED");
  return ok ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return Run(Parse(argc, argv));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "example_fit_template: %s\n", e.what());
    return 2;
  }
}
