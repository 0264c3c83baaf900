// The speed-accuracy study (docs/study/study.md): one configuration per
// process, timed as a whole solve (median of --repeats runs), with the process's peak
// resident memory, the solve's iterations and errors against a reference solution of
// the same scene saved by an earlier run (--save-reference). Prints one CSV row
// (--header prints the header). scripts/study.sh runs the whole study.
//
//   study --scene plate|faces [--level L] [--K K] [--mode interpolate|extrapolate|jacobian]
//         [--accuracy preview|default|reference] [--tolerance REL] [--absolute ABS]
//         [--solver newton|ceres] [--hessian hand|autodiff] [--linear pcg|cholesky]
//         [--ordering auto|amd|metis|nesdis] [--ceres-strategy lm|dogleg]
//         [--ceres-linear suitesparse|eigen|cgnr] [--extrapolation-solver quasi-newton|lu|ceres]
//         [--init linear|paper] [--coarse-to-fine 0|1] [--continuation N] [--threads N]
//         [--eta ETA] [--repeats R] [--max-iterations N] [--knob NAME --value V]
//         [--reference FILE] [--save-reference FILE]
//
// Scenes: "plate": data/plate.obj -> BendPlate(pi/2, pi/6) (data/plate_bent.obj at
// level 0) after L levels of midpoint subdivision of the flat plate (subdivision.h),
// the bend applied to the subdivided plate, so every level discretizes the same smooth
// deformation; mu = lambda = 1, eta = 1e-3 (Material's default). "faces":
// ../shared/data/faces/neutral.ply -> smile.ply, mu = lambda = 1, eta = 1/3 (the
// interpolation benchmark's); absent: prints "skipped" to stderr and no row (exit 0).
//
// Errors against the reference (energy E_ref and the reference's midpoint s_{K/2},
// or for --mode extrapolate its s_2): |E - E_ref| / E_ref and the max vertex distance
// over the bounding-box diagonal of A, after the best rigid alignment (Kabsch) of the
// two midpoints, since each inner shape's rigid placement is a gauge that depends on
// the initial path. Rows of a coarser mesh compare their vertices 0 .. n - 1, which
// subdivision keeps, with the same rows of the reference.
#include <sys/resource.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "shellspace/accuracy.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/extrapolation.h"
#include "shellspace/interpolation.h"
#include "shellspace/names.h"
#include "shellspace/procedural.h"
#include "shellspace/reference.h"
#include "shellspace/shape.h"
#include "shellspace/subdivision.h"
#include "shellspace/transport.h"

namespace shellspace {
namespace {

using Clock = std::chrono::steady_clock;

struct Scene {
  Topology topology;
  Positions a, b;
  Material material;
};

bool LoadScene(const std::string& name, int level, Scene* scene) {
  if (name == "plate") {
    const Shape plate = LoadShape(std::string(SHELLSPACE_DATA_DIR) + "/plate.obj");
    const SubdividedShapes fine = SubdivideMidpoint(plate.topology, {plate.positions}, level);
    scene->topology = fine.topology;
    scene->a = fine.shapes[0];
    scene->b = BendPlate(fine.shapes[0], M_PI / 2, M_PI / 6);
    scene->material = Material();
    return true;
  }
  if (name == "faces") {
    const std::string dir = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces/";
    if (!std::filesystem::exists(dir + "neutral.ply") || !std::filesystem::exists(dir + "smile.ply")) {
      std::cerr << "study: skipped (" << dir << " absent: the faces rows need ../shared/data/faces)\n";
      return false;
    }
    const Shape neutral = LoadShape(dir + "neutral.ply");
    const SubdividedShapes fine =
        SubdivideMidpoint(neutral.topology, {neutral.positions, LoadCompatiblePositions(dir + "smile.ply", neutral.topology)},
                          level);
    scene->topology = fine.topology;
    scene->a = fine.shapes[0];
    scene->b = fine.shapes[1];
    scene->material = Material{1.0, 1.0, 1.0 / 3.0};
    return true;
  }
  throw Error("study: unknown scene " + name);
}

// Max distance between the first rows of `x` and `y` after the best rigid motion of x
// (RigidlyAligned, transport.h).
double AlignedMaxDistance(const Positions& x, const Positions& y) {
  const Eigen::Index n = std::min(x.rows(), y.rows());
  const Positions top_x = x.topRows(n), top_y = y.topRows(n);
  return (RigidlyAligned(top_x, top_y) - top_y).rowwise().norm().maxCoeff();
}

struct Reference {
  double energy = 0.0;
  Positions shape;
};

bool ReadReference(const std::string& file, Reference* ref) {
  std::ifstream in(file);
  if (!in) return false;
  int n = 0;
  in >> ref->energy >> n;
  ref->shape.resize(n, 3);
  for (int i = 0; i < n; ++i) in >> ref->shape(i, 0) >> ref->shape(i, 1) >> ref->shape(i, 2);
  if (!in) throw Error("study: cannot read the reference " + file);
  return true;
}

void WriteReference(const std::string& file, double energy, const Positions& shape) {
  std::ofstream out(file + ".tmp");
  char line[200];
  std::snprintf(line, sizeof(line), "%.17g %d\n", energy, static_cast<int>(shape.rows()));
  out << line;
  for (Eigen::Index i = 0; i < shape.rows(); ++i) {
    std::snprintf(line, sizeof(line), "%.17g %.17g %.17g\n", shape(i, 0), shape(i, 1), shape(i, 2));
    out << line;
  }
  out.close();
  std::filesystem::rename(file + ".tmp", file);
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

struct Row {
  double seconds = 0.0;
  int repeats = 0;
  int iterations = 0, coarse_iterations = 0;
  bool converged = false;
  double energy = 0.0, el = 0.0;
  double t_derivatives = 0.0, t_linear = 0.0, t_line_search = 0.0;
  double rate = 0.0;  // elements per second (jacobian mode)
  Positions shape;    // the compared shape
};

const char* kHeader =
    "scene,knob,value,mode,K,vertices,accuracy,seconds,repeats,peak_mb,iterations,coarse_iterations,converged,"
    "path_energy,rel_energy_error,midpoint_distance,el_residual,t_derivatives,t_linear,t_line_search,"
    "elements_per_second\n";

int Main(int argc, char** argv) {
  std::map<std::string, std::string> flags = {
      {"scene", "plate"}, {"level", "0"}, {"K", "4"}, {"mode", "interpolate"}, {"accuracy", "default"},
      {"solver", "newton"}, {"hessian", "hand"}, {"linear", "pcg"}, {"ordering", "auto"},
      {"ceres-strategy", "lm"}, {"ceres-linear", "suitesparse"}, {"extrapolation-solver", "quasi-newton"},
      {"init", "linear"}, {"coarse-to-fine", "1"}, {"threads", "2"}, {"repeats", "1"}, {"knob", ""},
      {"value", ""}};
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--header") {
      std::printf("%s", kHeader);
      return 0;
    }
    if (arg.rfind("--", 0) != 0 || i + 1 >= argc) throw Error("study: bad argument " + arg + " (see bench/study.cc)");
    flags[arg.substr(2)] = argv[++i];
  }
  Scene scene;
  if (!LoadScene(flags["scene"], std::stoi(flags["level"]), &scene)) return 0;
  if (flags.count("eta")) scene.material.bending_weight = std::stod(flags["eta"]);
  const int K = std::stoi(flags["K"]);
  const int repeats = std::stoi(flags["repeats"]);
  const std::string mode = flags["mode"];
  const Accuracy accuracy = ParseName<Accuracy>(flags["accuracy"], "--accuracy");
  const int threads = std::stoi(flags["threads"]);
  const double diagonal = (scene.a.colwise().maxCoeff() - scene.a.colwise().minCoeff()).norm();
  auto progress = [](const std::string& line) { std::cerr << "  " << line << "\n"; };
  Row row;
  std::vector<double> times;
  double agreement_energy = NAN, agreement_hessian = NAN;  // jacobian mode

  if (mode == "interpolate") {
    InterpolationOptions options;
    ApplyAccuracy(accuracy, &options);
    if (flags.count("tolerance")) options.relative_tolerance = std::stod(flags["tolerance"]);
    if (flags.count("absolute")) options.absolute_tolerance = std::stod(flags["absolute"]);
    if (flags.count("max-iterations")) options.max_iterations = std::stoi(flags["max-iterations"]);
    if (flags.count("continuation")) options.continuation_levels = std::stoi(flags["continuation"]);
    options.solver = ParseName<InterpolationSolver>(flags["solver"], "--solver");
    options.hessian = ParseName<HessianSource>(flags["hessian"], "--hessian");
    options.linear_solver = ParseName<NewtonLinearSolver>(flags["linear"], "--linear");
    options.ordering = ParseName<FillOrdering>(flags["ordering"], "--ordering");
    options.ceres_strategy = ParseName<CeresStrategy>(flags["ceres-strategy"], "--ceres-strategy");
    options.ceres_linear_solver = ParseName<CeresLinearSolver>(flags["ceres-linear"], "--ceres-linear");
    options.initial_path = ParseName<InitialPath>(flags["init"], "--init");
    options.coarse_to_fine = flags["coarse-to-fine"] != "0";
    options.num_threads = threads;
    for (int r = 0; r < repeats; ++r) {
      options.progress = r == 0 ? std::function<void(const std::string&)>(progress) : nullptr;
      InterpolationReport report;
      const Path path = Interpolate(scene.topology, scene.a, scene.b, K, scene.material, options, &report);
      times.push_back(report.seconds);
      row.iterations = report.iterations;
      row.coarse_iterations = report.coarse_iterations;
      row.converged = report.converged;
      row.energy = report.path_energy;
      row.el = report.el_residual;
      row.t_derivatives = report.seconds_derivatives;
      row.t_linear = report.seconds_linear_solves;
      row.t_line_search = report.seconds_line_search;
      row.shape = path[K / 2];
      std::cerr << "  " << report.message << "\n";
    }
  } else if (mode == "extrapolate") {
    // One step from s_0 = A, s_1 = A + (B - A) / K.
    ExtrapolationOptions options;
    ApplyAccuracy(accuracy, &options);
    if (flags.count("tolerance")) options.relative_tolerance = std::stod(flags["tolerance"]);
    options.solver = ParseName<ExtrapolationSolver>(flags["extrapolation-solver"], "--extrapolation-solver");
    options.num_threads = threads;
    const Positions s1 = Blend(scene.a, scene.b, 1.0 / K);
    for (int r = 0; r < repeats; ++r) {
      ExtrapolationReport report;
      const Positions s2 = ExtrapolateStep(scene.topology, scene.a, s1, scene.material, options, &report);
      times.push_back(report.seconds);
      row.iterations = report.iterations;
      row.converged = report.converged;
      row.energy = ElasticEnergy(scene.topology, s1, s2, scene.material).total;
      row.el = report.residual;
      row.t_derivatives = report.seconds_derivatives;
      row.t_linear = report.seconds_linear_solves;
      row.shape = s2;
      std::cerr << "  " << report.message << "\n";
    }
  } else if (mode == "jacobian") {
    // Gradient and Hessian blocks of W[A, B] (all of them: undeformed, deformed, mixed),
    // hand-derived (reference.h) or by nested Jets of the functors (elastic_energy.h).
    const double elements = scene.topology.num_faces() + static_cast<double>(scene.topology.hinges.size());
    ElasticEnergyDerivatives first;
    for (int r = 0; r < repeats; ++r) {
      const Clock::time_point start = Clock::now();
      double energy = 0.0;
      Eigen::VectorXd gradient;
      if (flags["hessian"] == "autodiff") {
        const ElasticEnergyDerivatives d = AutodiffElasticEnergyDerivatives(scene.topology, scene.a, scene.b, scene.material);
        energy = d.energy.total;
        gradient = d.grad_deformed;
      } else {
        const reference::Derivatives d = reference::ElasticEnergyDerivatives(scene.topology, scene.a, scene.b, scene.material);
        energy = d.total;
        gradient = d.grad_deformed;
      }
      times.push_back(std::chrono::duration<double>(Clock::now() - start).count());
      row.energy = energy;
      row.el = gradient.lpNorm<Eigen::Infinity>();
      row.converged = true;
    }
    row.rate = elements / Median(times);
    // Agreement (outside the timing): relative differences of the energy and of every
    // Hessian block (max-norm over the largest entry) between the two.
    const reference::Derivatives h = reference::ElasticEnergyDerivatives(scene.topology, scene.a, scene.b, scene.material);
    const ElasticEnergyDerivatives j = AutodiffElasticEnergyDerivatives(scene.topology, scene.a, scene.b, scene.material);
    auto rel = [](const Eigen::SparseMatrix<double>& x, const Eigen::SparseMatrix<double>& y) {
      const Eigen::SparseMatrix<double> d = x - y;
      double dmax = 0.0, ymax = 0.0;
      for (int k = 0; k < d.outerSize(); ++k)
        for (Eigen::SparseMatrix<double>::InnerIterator it(d, k); it; ++it) dmax = std::max(dmax, std::abs(it.value()));
      for (int k = 0; k < y.outerSize(); ++k)
        for (Eigen::SparseMatrix<double>::InnerIterator it(y, k); it; ++it) ymax = std::max(ymax, std::abs(it.value()));
      return dmax / ymax;
    };
    agreement_energy = std::abs(h.total - j.energy.total) / std::abs(h.total);
    agreement_hessian = std::max({rel(h.hess_deformed, j.hess_deformed), rel(h.hess_undeformed, j.hess_undeformed),
                                  rel(h.hess_mixed, j.hess_mixed)});
  } else {
    throw Error("study: unknown --mode " + mode);
  }
  row.seconds = Median(times);
  row.repeats = repeats;

  // Jacobian rows: the error columns hold the hand-derived / autodiff agreement.
  double energy_error = agreement_energy, distance = agreement_hessian;
  if (flags.count("save-reference") && row.shape.size() > 0) WriteReference(flags["save-reference"], row.energy, row.shape);
  Reference ref;
  if (flags.count("reference") && ReadReference(flags["reference"], &ref)) {
    energy_error = std::abs(row.energy - ref.energy) / std::abs(ref.energy);
    if (row.shape.size() > 0) distance = AlignedMaxDistance(row.shape, ref.shape) / diagonal;
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  std::printf("%s,%s,%s,%s,%d,%d,%s,%.4g,%d,%.0f,%d,%d,%d,%.15g,%.3e,%.3e,%.3e,%.3g,%.3g,%.3g,%.4g\n",
              flags["scene"].c_str(), flags["knob"].c_str(), flags["value"].c_str(), mode.c_str(), K,
              scene.topology.num_vertices, NameOf(accuracy).c_str(), row.seconds, row.repeats,
              usage.ru_maxrss / 1024.0, row.iterations, row.coarse_iterations, row.converged, row.energy, energy_error,
              distance, row.el, row.t_derivatives, row.t_linear, row.t_line_search, row.rate);
  return 0;
}

}  // namespace
}  // namespace shellspace

int main(int argc, char** argv) {
  try {
    return shellspace::Main(argc, argv);
  } catch (const std::exception& e) {
    std::cerr << "study: error: " << e.what() << "\n";
    return 1;
  }
}
