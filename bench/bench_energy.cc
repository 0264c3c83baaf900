// Cost of evaluating W[s, s~] with derivatives on a ~7000-vertex mesh: the Ceres
// functors (autodiff) against the hand-derived reference. Uses the faces of
// ../shared/data/faces (neutral -> smile) when present, otherwise a procedural plate
// of 85 x 85 vertices rolled by pi.
//
//   build/bench/bench_energy [--benchmark_filter=...]
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <ceres/crs_matrix.h>
#include <ceres/problem.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/procedural.h"
#include "shellspace/reference.h"
#include "shellspace/shape.h"

namespace shellspace {
namespace {

struct Scene {
  Topology topology;
  Positions undeformed, deformed;
  Material material{1.0, 1.0, 1.0 / 3.0};
};

const Scene& GetScene() {
  static const Scene scene = [] {
    const std::string dir = std::string(SHELLSPACE_SHARED_DATA_DIR) + "/faces/";
    Scene s;
    if (std::filesystem::exists(dir + "neutral.ply") && std::filesystem::exists(dir + "smile.ply")) {
      const Shape shape = LoadShape(dir + "neutral.ply");
      s.topology = shape.topology;
      s.undeformed = shape.positions;
      s.deformed = LoadCompatiblePositions(dir + "smile.ply", shape.topology);
      std::cerr << "bench_energy: faces neutral -> smile, ";
    } else {
      const TriangleMesh plate = MakePlate(84, 84);
      s.topology = Topology::FromFaces(plate.faces, plate.vertices.rows());
      s.undeformed = plate.vertices;
      s.deformed = RollPlate(plate.vertices, M_PI);
      std::cerr << "bench_energy: ../shared/data/faces absent, procedural plate, ";
    }
    std::cerr << s.topology.num_vertices << " vertices, " << s.topology.num_faces() << " faces, "
              << s.topology.hinges.size() << " hinges\n";
    return s;
  }();
  return scene;
}

// Ceres Problem::Evaluate of cost and gradient; `undeformed_variable` chooses the
// full functors (both shapes variable) or the rest-precomputed ones.
void AutodiffGradient(benchmark::State& state, bool undeformed_variable) {
  const Scene& s = GetScene();
  Positions x = s.undeformed, y = s.deformed;
  ceres::Problem::Options problem_options;
  ceres::Problem problem(problem_options);
  ElasticEnergyOptions options;
  options.undeformed_constant = !undeformed_variable;
  AddElasticEnergy(&problem, s.topology, x.data(), y.data(), s.material, options);
  ceres::Problem::EvaluateOptions eval;
  eval.num_threads = 1;
  double cost = 0;
  std::vector<double> gradient;
  for (auto _ : state) {
    problem.Evaluate(eval, &cost, nullptr, &gradient, nullptr);
    benchmark::DoNotOptimize(gradient.data());
  }
  state.counters["energy"] = cost;
}
void BM_AutodiffGradientBothShapes(benchmark::State& state) { AutodiffGradient(state, true); }
void BM_AutodiffGradientDeformedOnly(benchmark::State& state) { AutodiffGradient(state, false); }

void BM_AutodiffJacobianDeformedOnly(benchmark::State& state) {
  const Scene& s = GetScene();
  Positions x = s.undeformed, y = s.deformed;
  ceres::Problem problem;
  ElasticEnergyOptions options;
  options.undeformed_constant = true;
  AddElasticEnergy(&problem, s.topology, x.data(), y.data(), s.material, options);
  ceres::Problem::EvaluateOptions eval;
  ceres::CRSMatrix jacobian;
  std::vector<double> residuals;
  for (auto _ : state) {
    problem.Evaluate(eval, nullptr, &residuals, nullptr, &jacobian);
    benchmark::DoNotOptimize(jacobian.values.data());
  }
}

void BM_ReferenceEnergyOnly(benchmark::State& state) {
  const Scene& s = GetScene();
  for (auto _ : state) {
    const auto d = reference::ElasticEnergyDerivatives(s.topology, s.undeformed, s.deformed, s.material,
                                                       {true, true, false, false});
    benchmark::DoNotOptimize(d.total);
  }
}

void BM_ReferenceGradient(benchmark::State& state) {
  const Scene& s = GetScene();
  for (auto _ : state) {
    const auto d = reference::ElasticEnergyDerivatives(s.topology, s.undeformed, s.deformed, s.material,
                                                       {true, true, true, false});
    benchmark::DoNotOptimize(d.grad_deformed.data());
  }
}

void BM_ReferenceGradientAndHessians(benchmark::State& state) {
  const Scene& s = GetScene();
  Eigen::Index nonzeros = 0;
  for (auto _ : state) {
    const auto d = reference::ElasticEnergyDerivatives(s.topology, s.undeformed, s.deformed, s.material);
    nonzeros = d.hess_deformed.nonZeros();
    benchmark::DoNotOptimize(nonzeros);
  }
  state.counters["hessian_nonzeros"] = static_cast<double>(nonzeros);
}

void BM_NestedJetGradientAndHessians(benchmark::State& state) {
  const Scene& s = GetScene();
  for (auto _ : state) {
    const auto d = AutodiffElasticEnergyDerivatives(s.topology, s.undeformed, s.deformed, s.material);
    benchmark::DoNotOptimize(d.hess_deformed.nonZeros());
  }
}

BENCHMARK(BM_AutodiffGradientBothShapes)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AutodiffGradientDeformedOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_AutodiffJacobianDeformedOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReferenceEnergyOnly)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReferenceGradient)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ReferenceGradientAndHessians)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_NestedJetGradientAndHessians)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace shellspace

BENCHMARK_MAIN();
