// The evaluation of statistical shape models (docs/collections.md):
// principal geodesic analysis at the geodesic mean (pga.h) against Euclidean PCA of
// the vertex positions after rigid alignment, by compactness, generalization and
// specificity, with one pair of error measures for both.
//
//   pga_evaluation --collection faces|plates|FOLDER [--K K] [--samples N] [--seed S]
//                  [--threads T] [--eta ETA] [--logarithms-only 1]
//
// Collections: "faces": ../shared/data/faces/*.ply (7118 vertices), eta = 1/3, the outer
// boundary loop fixed (absent: prints "skipped" to stderr, exit 0); "plates": the shapes of
// data/collection/ (every .obj/.ply there, sorted by name; absent: skipped); FOLDER:
// the meshes of that folder, eta = 1e-3 unless --eta, nothing fixed.
//
// Error measures, the same for both models: W[s, r] (the shape s undeformed, the model's
// shape r deformed; invariant under rigid motions of either) and the RMS vertex distance
// sqrt(sum_v a_v |s_v - r'_v|^2 / sum_v a_v), a_v the lumped vertex areas of s and r' = r
// rigidly aligned onto s (Kabsch with those weights; with fixed vertices, which pin the
// placement, no alignment). PCA: generalized Procrustes alignment of the shapes (every
// shape aligned onto the current mean, the mean recomputed, until it stops moving),
// then the eigen-decomposition of the covariance of the aligned positions in the
// lumped-area inner product of the mean; reconstruction r = mean + sum_j c_j e_j with
// c_j = <s aligned onto the mean - mean, e_j>. PGA: pga.h, the same K for the mean, the
// logarithms and the exponentials.
//
//  - Compactness: the cumulative explained variance of the first J modes.
//  - Generalization (leave-one-out): for each shape, the model of the others (mean and
//    modes computed without it), the shape projected onto its first J modes and
//    reconstructed; the errors averaged over the shapes.
//  - Specificity: N random shapes per J from the model of all shapes, with the same
//    standard normal z_j for both models (c_j = z_j sigma_j), PGA: Exp_m(sum c_j u_j),
//    PCA: mean + sum c_j e_j; the error to the nearest training shape (min over the
//    shapes of each measure), averaged over the samples.
// Also measured: the logarithms warm-started from the mean's reversed paths against
// cold ones (iterations, seconds), concurrent workers against one worker on every
// thread and one on one thread; --logarithms-only 1 stops after these.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "shellspace/elastic_energy.h"
#include "shellspace/metric.h"
#include "shellspace/pga.h"
#include "shellspace/shape.h"
#include "shellspace/transport.h"
#include "shellspace/vertex_selection.h"

namespace shellspace {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

struct Collection {
  std::string name;
  Topology topology;
  std::vector<Positions> shapes;
  Material material;
  std::vector<bool> fixed;
};

bool LoadFolder(const std::string& folder, Collection* c) {
  std::error_code error;
  if (!std::filesystem::is_directory(folder, error)) return false;
  std::vector<std::string> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    const std::string ext = entry.path().extension().string();
    if (ext == ".obj" || ext == ".ply") files.push_back(entry.path().string());
  }
  std::sort(files.begin(), files.end());
  if (files.size() < 3) return false;
  Shape first = LoadShape(files[0]);
  c->topology = first.topology;
  c->shapes = {first.positions};
  for (size_t i = 1; i < files.size(); ++i) c->shapes.push_back(LoadCompatiblePositions(files[i], c->topology));
  std::fprintf(stderr, "%s: %zu shapes of %d vertices\n", folder.c_str(), files.size(), c->topology.num_vertices);
  return true;
}

// The two error measures of the top.
struct Errors {
  double energy = 0.0, rms = 0.0;
};
Errors Measure(const Collection& c, const Positions& s, const Positions& r) {
  const bool align = std::find(c.fixed.begin(), c.fixed.end(), true) == c.fixed.end();
  return {ElasticEnergy(c.topology, s, r, c.material).total, AlignedRmsDistance(c.topology, s, r, align)};
}

// Euclidean PCA after generalized Procrustes alignment, in the lumped-area inner product.
struct Pca {
  Positions mean;
  Eigen::VectorXd areas, variances;
  std::vector<Positions> modes;  // area-orthonormal
  bool align = true;

  Positions Aligned(const Positions& s) const { return align ? RigidlyAligned(s, mean, areas) : s; }
  double Dot(const Positions& a, const Positions& b) const {
    return (a.array() * b.array()).rowwise().sum().matrix().dot(areas);
  }
  Positions Reconstruct(const Positions& s, int J) const {
    const Positions d = Aligned(s) - mean;
    Positions r = mean;
    for (int j = 0; j < J; ++j) r += Dot(d, modes[j]) * modes[j];
    return r;
  }
};

Pca FitPca(const Collection& c, const std::vector<Positions>& shapes) {
  Pca pca;
  pca.align = std::find(c.fixed.begin(), c.fixed.end(), true) == c.fixed.end();
  const int n = static_cast<int>(shapes.size());
  std::vector<Positions> aligned = shapes;
  pca.mean = shapes[0];
  for (int iteration = 0; iteration < 100; ++iteration) {
    pca.areas = LumpedVertexAreas(c.topology, pca.mean);
    for (int i = 0; i < n; ++i) aligned[i] = pca.Aligned(shapes[i]);
    Positions mean = Positions::Zero(pca.mean.rows(), 3);
    for (const Positions& s : aligned) mean += s / n;
    const double change = (mean - pca.mean).norm();
    pca.mean = mean;
    if (!pca.align || change < 1e-13 * mean.norm()) break;
  }
  pca.areas = LumpedVertexAreas(c.topology, pca.mean);
  for (int i = 0; i < n; ++i) aligned[i] = pca.Aligned(shapes[i]);
  Eigen::MatrixXd gram(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) gram(i, j) = pca.Dot(aligned[i] - pca.mean, aligned[j] - pca.mean) / n;
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eigen(gram);
  pca.variances = eigen.eigenvalues().reverse().cwiseMax(0.0);
  for (int j = 0; j < n - 1; ++j) {
    const Eigen::VectorXd b = eigen.eigenvectors().col(n - 1 - j);
    Positions mode = Positions::Zero(pca.mean.rows(), 3);
    for (int i = 0; i < n; ++i) mode += b(i) * (aligned[i] - pca.mean);
    mode /= std::sqrt(n * pca.variances(j));
    pca.modes.push_back(mode);
  }
  return pca;
}

struct Settings {
  int K = 2, samples = 10, threads = DefaultNumThreads();
  unsigned seed = 1;
  bool logarithms_only = false;
};

GeodesicPgaOptions PipelineOptions(const Collection& c, const Settings& s) {
  GeodesicPgaOptions options;
  options.pga.num_steps = s.K;
  options.pga.fixed.mask = c.fixed;
  options.pga.num_threads = s.threads;
  options.pga.extrapolation.num_threads = s.threads;
  options.mean.num_threads = s.threads;
  return options;
}

void Evaluate(const Collection& c, const Settings& s) {
  const int n = static_cast<int>(c.shapes.size());
  std::printf("## %s: %d shapes, %d vertices, eta = %.6g, K = %d, %s\n\n", c.name.c_str(), n, c.topology.num_vertices,
              c.material.bending_weight, s.K,
              std::count(c.fixed.begin(), c.fixed.end(), true) ? "boundary fixed" : "nothing fixed");
  GeodesicPgaOptions options = PipelineOptions(c, s);
  Clock::time_point start = Clock::now();
  const GeodesicPgaResult full = GeodesicPga(c.topology, c.shapes, c.material, options);
  const double seconds_full = Since(start);
  const Pca pca = FitPca(c, c.shapes);
  if (!full.converged) std::printf("(the full model did not converge: %s)\n", full.message.c_str());

  // The logarithms: warm (as computed), cold, and cold on one worker.
  auto log_line = [n](const char* what, const PgaReport& r) {
    int iterations = 0;
    for (const LogarithmInfo& l : r.logarithms) iterations += l.iterations + l.coarse_iterations;
    std::printf("| %s | %d | %d | %.2f |\n", what, r.workers, iterations, r.seconds_logarithms);
    (void)n;
  };
  PgaOptions cold = options.pga;
  cold.max_modes = n - 1;
  PgaReport cold_report, one_worker_report, serial_report;
  PrincipalGeodesicAnalysis(c.topology, c.shapes, full.model.mean, c.material, cold, &cold_report);
  cold.num_workers = 1;
  PrincipalGeodesicAnalysis(c.topology, c.shapes, full.model.mean, c.material, cold, &one_worker_report);
  cold.num_threads = 1;
  PrincipalGeodesicAnalysis(c.topology, c.shapes, full.model.mean, c.material, cold, &serial_report);
  std::printf(
      "Full model: geodesic mean %.2f s (%d Newton iterations after %d of the elastic average), "
      "PGA %.2f s, in all %.2f s.\n\n",
      full.mean_report.seconds, full.mean_report.iterations, full.mean_report.elastic_average_iterations,
      full.report.seconds, seconds_full);
  std::printf("| logarithms m -> s_i | workers | Newton iterations | seconds |\n|---|---|---|---|\n");
  log_line("warm-started from the mean's paths", full.report);
  log_line("cold (linear blend)", cold_report);
  log_line("cold, one worker on every thread", one_worker_report);
  log_line("cold, one worker, one thread", serial_report);
  std::printf("\n");

  if (s.logarithms_only) return;

  // Compactness.
  const Eigen::VectorXd pga_fraction = full.model.ExplainedFractions();
  const Eigen::VectorXd pca_fraction = pca.variances / pca.variances.sum();
  std::printf(
      "| J | PGA variance | PGA cumulative | PCA variance (area-weighted, length^4) | PCA cumulative |\n"
      "|---|---|---|---|---|\n");
  double pga_cumulative = 0.0, pca_cumulative = 0.0;
  for (int j = 0; j < n - 1; ++j) {
    pga_cumulative += pga_fraction(j);
    pca_cumulative += pca_fraction(j);
    std::printf("| %d | %.6g | %.4f | %.6g | %.4f |\n", j + 1, full.model.variances(j), pga_cumulative,
                pca.variances(j), pca_cumulative);
  }
  std::printf("\n");

  // Generalization.
  const int loo_modes = n - 2;
  std::vector<Errors> pga_loo(loo_modes), pca_loo(loo_modes);
  int unconverged = 0;
  start = Clock::now();
  for (int left = 0; left < n; ++left) {
    std::vector<Positions> rest;
    for (int i = 0; i < n; ++i)
      if (i != left) rest.push_back(c.shapes[i]);
    const GeodesicPgaResult model = GeodesicPga(c.topology, rest, c.material, options);
    const Pca pca_rest = FitPca(c, rest);
    if (!model.converged) {
      ++unconverged;
      std::fprintf(stderr, "model without shape %d: %s\n", left, model.message.c_str());
    }
    for (int J = 1; J <= loo_modes; ++J) {
      const Projection p =
          Project(c.topology, model.model, c.shapes[left], J, options.pga.interpolation, options.pga.extrapolation);
      if (!p.converged) {
        ++unconverged;
        std::fprintf(stderr, "projection of shape %d on %d modes: %s\n", left, J, p.message.c_str());
      }
      const Errors e = Measure(c, c.shapes[left], p.reconstruction);
      const Errors f = Measure(c, c.shapes[left], pca_rest.Reconstruct(c.shapes[left], J));
      pga_loo[J - 1].energy += e.energy / n;
      pga_loo[J - 1].rms += e.rms / n;
      pca_loo[J - 1].energy += f.energy / n;
      pca_loo[J - 1].rms += f.rms / n;
    }
    std::fprintf(stderr, "leave-one-out %d of %d done (%.1f s)\n", left + 1, n, Since(start));
  }
  std::printf("Generalization (leave-one-out, %d models of %d shapes, %.1f s%s):\n\n", n, n - 1, Since(start),
              unconverged ? ", some solves unconverged" : "");
  std::printf("| J | PGA W[s, r] | PCA W[s, r] | PGA RMS distance | PCA RMS distance |\n|---|---|---|---|---|\n");
  for (int J = 1; J <= loo_modes; ++J)
    std::printf("| %d | %.6g | %.6g | %.6g | %.6g |\n", J, pga_loo[J - 1].energy, pca_loo[J - 1].energy,
                pga_loo[J - 1].rms, pca_loo[J - 1].rms);
  std::printf("\n");

  // Specificity.
  std::mt19937 rng(s.seed);
  std::normal_distribution<double> normal;
  std::printf("Specificity (%d samples per J, nearest training shape):\n\n", s.samples);
  std::printf(
      "| J | PGA W[s, sample] | PCA W[s, sample] | PGA RMS distance | PCA RMS distance |\n"
      "|---|---|---|---|---|\n");
  start = Clock::now();
  for (int J = 1; J <= n - 1; ++J) {
    Errors pga_spec, pca_spec;
    for (int k = 0; k < s.samples; ++k) {
      Eigen::VectorXd z(J);
      for (int j = 0; j < J; ++j) z(j) = normal(rng);
      Eigen::VectorXd c_pga = z, c_pca = z;
      Positions pca_sample = pca.mean;
      for (int j = 0; j < J; ++j) {
        c_pga(j) *= std::sqrt(full.model.variances(j));
        c_pca(j) *= std::sqrt(pca.variances(j));
        pca_sample += c_pca(j) * pca.modes[j];
      }
      const Positions pga_sample = ModelShape(c.topology, full.model, c_pga, options.pga.extrapolation);
      Errors best_pga{INFINITY, INFINITY}, best_pca{INFINITY, INFINITY};
      for (const Positions& shape : c.shapes) {
        const Errors e = Measure(c, shape, pga_sample), f = Measure(c, shape, pca_sample);
        best_pga = {std::min(best_pga.energy, e.energy), std::min(best_pga.rms, e.rms)};
        best_pca = {std::min(best_pca.energy, f.energy), std::min(best_pca.rms, f.rms)};
      }
      pga_spec.energy += best_pga.energy / s.samples;
      pga_spec.rms += best_pga.rms / s.samples;
      pca_spec.energy += best_pca.energy / s.samples;
      pca_spec.rms += best_pca.rms / s.samples;
    }
    std::printf("| %d | %.6g | %.6g | %.6g | %.6g |\n", J, pga_spec.energy, pca_spec.energy, pga_spec.rms,
                pca_spec.rms);
  }
  std::printf("\n(specificity %.1f s)\n\n", Since(start));
}

}  // namespace
}  // namespace shellspace

int main(int argc, char** argv) {
  using namespace shellspace;
  Settings settings;
  std::string collection = "plates";
  double eta = -1.0;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i], value = argv[i + 1];
    if (flag == "--collection")
      collection = value;
    else if (flag == "--K")
      settings.K = std::stoi(value);
    else if (flag == "--samples")
      settings.samples = std::stoi(value);
    else if (flag == "--seed")
      settings.seed = static_cast<unsigned>(std::stoul(value));
    else if (flag == "--threads")
      settings.threads = std::stoi(value);
    else if (flag == "--logarithms-only")
      settings.logarithms_only = value == "1";
    else if (flag == "--eta")
      eta = std::stod(value);
    else {
      std::cerr << "pga_evaluation: unknown flag " << flag << "\n";
      return 2;
    }
  }
  Collection c;
  c.name = collection;
  std::string folder = collection;
  if (collection == "faces") folder = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces";
  if (collection == "plates") folder = std::string(SHELLSPACE_DATA_DIR) + "/collection";
  try {
    if (!LoadFolder(folder, &c)) {
      std::cerr << "pga_evaluation: skipped: no collection of at least 3 meshes in " << folder << "\n";
      return 0;
    }
    if (collection == "faces") {
      c.material.bending_weight = 1.0 / 3.0;
      // The outer boundary loop (through vertex 6137), as in the interpolation benchmark.
      c.fixed = VertexMask(BoundaryVertices(c.topology, 6137), c.topology.num_vertices);
    }
    if (eta >= 0.0) c.material.bending_weight = eta;
    Evaluate(c, settings);
  } catch (const Error& e) {
    std::cerr << "pga_evaluation: error: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
