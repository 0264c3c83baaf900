// The elastic average and the geodesic mean (mean.h): the defining properties of each
// (first-order optimality from the hand-derived gradients, minimality against
// perturbations), their special cases, invariance under rigid motions of the inputs,
// and bad input.
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <random>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/interpolation.h"
#include "shellspace/mean.h"
#include "shellspace/procedural.h"
#include "shellspace/reference.h"
#include "shellspace/vertex_selection.h"
#include "test_util.h"

namespace shellspace {
namespace {

struct Collection {
  Topology topology;
  std::vector<Positions> shapes;
};

// A small plate deformed three ways: rolled, bent in two directions, bumped.
Collection MakeCollection() {
  const TriangleMesh plate = MakePlate(8, 8);
  Collection c{Topology::FromFaces(plate.faces, plate.vertices.rows()), {}};
  c.shapes = {RollPlate(plate.vertices, 0.5), BendPlate(plate.vertices, 0.4, 0.2), AddBump(plate.vertices, 0.15, 0.3)};
  return c;
}

const Material kMaterial{1.0, 1.0, 1e-2};

// d/ds sum_i a_i W[s_i, s] from the hand-derived reference, vertex-major (3m).
Eigen::VectorXd AverageGradient(const Collection& c, const std::vector<double>& weights, const Positions& mean) {
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3 * c.topology.num_vertices);
  reference::Selection selection;
  selection.hessians = false;
  for (std::size_t i = 0; i < c.shapes.size(); ++i)
    g += weights[i] * reference::ElasticEnergyDerivatives(c.topology, c.shapes[i], mean, kMaterial, selection).grad_deformed;
  return g;
}

double AverageObjective(const Collection& c, const std::vector<double>& weights, const Positions& mean) {
  double objective = 0.0;
  for (std::size_t i = 0; i < c.shapes.size(); ++i)
    objective += weights[i] * ElasticEnergy(c.topology, c.shapes[i], mean, kMaterial).total;
  return objective;
}

MeanOptions Serial() {
  MeanOptions options;
  options.num_threads = 1;
  return options;
}

TEST(ElasticAverage, OfOneShapeIsThatShape) {
  const Collection c = MakeCollection();
  MeanReport report;
  const Positions mean = ElasticAverage(c.topology, {c.shapes[1]}, kMaterial, Serial(), &report);
  EXPECT_TRUE(report.converged) << report.message;
  EXPECT_EQ(report.start_index, 0);
  EXPECT_LE((mean - c.shapes[1]).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LE(report.objective, 1e-20);
}

TEST(ElasticAverage, WithWeightsOneAndZeroIsTheFirst) {
  const Collection c = MakeCollection();
  MeanOptions options = Serial();
  options.weights = {1.0, 0.0};
  MeanReport report;
  const Positions mean = ElasticAverage(c.topology, {c.shapes[0], c.shapes[2]}, kMaterial, options, &report);
  EXPECT_TRUE(report.converged) << report.message;
  EXPECT_LE((mean - c.shapes[0]).cwiseAbs().maxCoeff(), 1e-12);
  // From the other input the solve has to travel: the weights decide, not the start.
  options.initial_mean = c.shapes[2];
  const Positions travelled = ElasticAverage(c.topology, {c.shapes[0], c.shapes[2]}, kMaterial, options, &report);
  EXPECT_TRUE(report.converged) << report.message;
  EXPECT_GT(report.iterations, 0);
  EXPECT_LE(testing::AlignedDistance(travelled, c.shapes[0]), 1e-6);
}

TEST(ElasticAverage, IsAStationaryPointAndAMinimum) {
  const Collection c = MakeCollection();
  MeanOptions options = Serial();
  options.weights = {1.0, 2.0, 1.0};
  MeanReport report;
  const Positions mean = ElasticAverage(c.topology, c.shapes, kMaterial, options, &report);
  ASSERT_TRUE(report.converged) << report.message;
  ASSERT_EQ(report.weights.size(), 3u);
  EXPECT_DOUBLE_EQ(report.weights[1], 0.5);
  // The hand-derived gradient vanishes, to the tolerance the solve applied.
  const double gradient = AverageGradient(c, report.weights, mean).cwiseAbs().maxCoeff();
  EXPECT_LE(gradient, std::max(report.tolerance, 2 * report.el_residual));
  EXPECT_LE(gradient, 1e-8 * report.initial_el_residual);
  const double objective = AverageObjective(c, report.weights, mean);
  EXPECT_NEAR(report.objective, objective, 1e-12 * objective);
  // Not a saddle: every perturbation raises the objective, by a second-order amount.
  std::mt19937 rng(7);
  for (double amplitude : {1e-3, 1e-2}) {
    for (int trial = 0; trial < 4; ++trial) {
      const Positions perturbed = testing::Perturb(mean, amplitude, &rng);
      EXPECT_GT(AverageObjective(c, report.weights, perturbed), objective) << amplitude;
    }
  }
  // Away from every input: a real average.
  for (const Positions& s : c.shapes) EXPECT_GT(testing::AlignedDistance(mean, s), 1e-2);
}

TEST(ElasticAverage, RigidlyMovedInputsGiveACongruentMean) {
  const Collection c = MakeCollection();
  MeanReport report;
  const Positions mean = ElasticAverage(c.topology, c.shapes, kMaterial, Serial(), &report);
  ASSERT_TRUE(report.converged) << report.message;
  std::mt19937 rng(3);
  Collection moved = c;
  for (Positions& s : moved.shapes) s = testing::RandomRigidMotion(s, &rng);
  MeanReport moved_report;
  const Positions moved_mean = ElasticAverage(c.topology, moved.shapes, kMaterial, Serial(), &moved_report);
  ASSERT_TRUE(moved_report.converged) << moved_report.message;
  EXPECT_LE(testing::AlignedDistance(mean, moved_mean), 1e-7);
  EXPECT_NEAR(moved_report.objective, report.objective, 1e-9 * report.objective);
}

TEST(ElasticAverage, FixedVerticesSitAtTheWeightedAverage) {
  const Collection c = MakeCollection();
  MeanOptions options = Serial();
  options.fixed.mask = VertexMask(BoundaryVertices(c.topology), c.topology.num_vertices);
  MeanReport report;
  const Positions mean = ElasticAverage(c.topology, c.shapes, kMaterial, options, &report);
  ASSERT_TRUE(report.converged) << report.message;
  const Eigen::VectorXd g = AverageGradient(c, report.weights, mean);
  for (int v = 0; v < c.topology.num_vertices; ++v) {
    if (options.fixed.mask[v]) {
      const Eigen::RowVector3d average = (c.shapes[0].row(v) + c.shapes[1].row(v) + c.shapes[2].row(v)) / 3.0;
      EXPECT_LE((mean.row(v) - average).cwiseAbs().maxCoeff(), 1e-15);
    } else {
      EXPECT_LE(g.segment<3>(3 * v).cwiseAbs().maxCoeff(), std::max(report.tolerance, 2 * report.el_residual));
    }
  }
}

TEST(ElasticAverage, ResultDoesNotDependOnTheThreadCount) {
  const Collection c = MakeCollection();
  MeanOptions options = Serial();
  const Positions one = ElasticAverage(c.topology, c.shapes, kMaterial, options);
  options.num_threads = 2;
  const Positions two = ElasticAverage(c.topology, c.shapes, kMaterial, options);
  EXPECT_EQ((one - two).cwiseAbs().maxCoeff(), 0.0);
}

TEST(GeodesicMean, IsStationaryInEveryShapeAndAMinimum) {
  const Collection c = MakeCollection();
  const int K = 3;
  MeanReport report;
  const GeodesicMeanResult result = GeodesicMean(c.topology, c.shapes, K, kMaterial, Serial(), &report);
  ASSERT_TRUE(report.converged) << report.message;
  ASSERT_EQ(result.paths.size(), 3u);
  EXPECT_GT(report.elastic_average_iterations, 0);
  // Each path is a discrete geodesic from its input to the mean ...
  const double tolerance = std::max(report.tolerance, 2 * report.el_residual);
  double objective = 0.0;
  for (std::size_t i = 0; i < c.shapes.size(); ++i) {
    const Path& path = result.paths[i];
    ASSERT_EQ(path.size(), K + 1u);
    EXPECT_EQ((path.front() - c.shapes[i]).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((path.back() - result.mean).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_LE(PathEulerLagrangeResidual(c.topology, path, kMaterial) / 3.0, tolerance);
    objective += EvaluatePathEnergy(c.topology, path, kMaterial).energy / 3.0;
  }
  EXPECT_NEAR(report.objective, objective, 1e-12 * objective);
  // ... and the mean is stationary: sum_i a_i K d_2 W[s_{i,K-1}, mean] = 0.
  reference::Selection selection;
  selection.hessians = false;
  Eigen::VectorXd g = Eigen::VectorXd::Zero(3 * c.topology.num_vertices);
  for (const Path& path : result.paths)
    g += K / 3.0 *
         reference::ElasticEnergyDerivatives(c.topology, path[K - 1], result.mean, kMaterial, selection).grad_deformed;
  EXPECT_LE(g.cwiseAbs().maxCoeff(), tolerance);
  // Perturbing the mean (with the paths re-solved for it) raises the objective.
  std::mt19937 rng(11);
  InterpolationOptions geodesic;
  geodesic.num_threads = 1;
  for (int trial = 0; trial < 2; ++trial) {
    const Positions perturbed = testing::Perturb(result.mean, 1e-2, &rng);
    double perturbed_objective = 0.0;
    for (const Positions& s : c.shapes) {
      InterpolationReport r;
      Interpolate(c.topology, s, perturbed, K, kMaterial, geodesic, &r);
      ASSERT_TRUE(r.converged) << r.message;
      perturbed_objective += r.path_energy / 3.0;
    }
    EXPECT_GT(perturbed_objective, objective);
  }
  // It is not the elastic average (the objectives differ).
  MeanReport average;
  const Positions elastic = ElasticAverage(c.topology, c.shapes, kMaterial, Serial(), &average);
  EXPECT_GT(testing::AlignedDistance(elastic, result.mean), 1e-4);
}

TEST(GeodesicMean, OfTwoShapesIsNearTheMidpointOfTheirGeodesic) {
  // With paths from both inputs into the mean, the two halves of the 2K-step geodesic
  // run in opposite directions. W is symmetric to second order, so the objectives
  // differ by a third-order term, their gradients by a second-order one, and the mean
  // and the midpoint by a distance that falls like the deformation squared.
  const Collection c = MakeCollection();
  const int K = 2;
  double previous_gap = 0.0;
  for (double scale : {1.0, 0.5}) {
    const TriangleMesh plate = MakePlate(8, 8);
    const Positions a = RollPlate(plate.vertices, 0.6 * scale), b = BendPlate(plate.vertices, -0.4 * scale, 0.3 * scale);
    MeanReport report;
    const GeodesicMeanResult result = GeodesicMean(c.topology, {a, b}, K, kMaterial, Serial(), &report);
    ASSERT_TRUE(report.converged) << report.message;
    InterpolationOptions options;
    options.num_threads = 1;
    const Path geodesic = Interpolate(c.topology, a, b, 2 * K, kMaterial, options);
    const double gap = testing::AlignedDistance(geodesic[K], result.mean);
    const double size = testing::AlignedDistance(a, b);
    EXPECT_LE(gap, 0.01 * size) << scale;
    if (previous_gap > 0.0) EXPECT_LT(gap, 0.35 * previous_gap);  // second order: about 1/4 (first: 1/2)
    previous_gap = gap;
  }
}

TEST(GeodesicMean, WithOneStepIsTheElasticAverage) {
  const Collection c = MakeCollection();
  MeanReport report;
  const GeodesicMeanResult result = GeodesicMean(c.topology, c.shapes, 1, kMaterial, Serial(), &report);
  ASSERT_TRUE(report.converged);
  const Positions elastic = ElasticAverage(c.topology, c.shapes, kMaterial, Serial());
  EXPECT_EQ((result.mean - elastic).cwiseAbs().maxCoeff(), 0.0);
  ASSERT_EQ(result.paths.size(), 3u);
  EXPECT_EQ(result.paths[0].size(), 2u);
}

TEST(GeodesicMean, ZeroWeightInputsHaveNoPath) {
  const Collection c = MakeCollection();
  MeanOptions options = Serial();
  options.weights = {1.0, 1.0, 0.0};
  MeanReport report;
  const GeodesicMeanResult result = GeodesicMean(c.topology, c.shapes, 2, kMaterial, options, &report);
  ASSERT_TRUE(report.converged) << report.message;
  EXPECT_TRUE(result.paths[2].empty());
  EXPECT_EQ(report.energies[2], 0.0);
  MeanReport pair;
  options.weights.clear();
  const GeodesicMeanResult two = GeodesicMean(c.topology, {c.shapes[0], c.shapes[1]}, 2, kMaterial, options, &pair);
  EXPECT_LE(testing::AlignedDistance(two.mean, result.mean), 1e-8);
}

// `size` processes simulated by threads: an all-gather through shared memory.
class ThreadProcesses {
 public:
  explicit ThreadProcesses(int size) : size_(size), slots_(size) {}
  ProcessGroup Group(int rank) {
    ProcessGroup group;
    group.rank = rank;
    group.size = size_;
    group.all_gather = [this, rank](const std::vector<double>& values) { return AllGather(rank, values); };
    return group;
  }

 private:
  std::vector<std::vector<double>> AllGather(int rank, const std::vector<double>& values) {
    std::unique_lock<std::mutex> lock(mutex_);
    const long round = round_;
    slots_[rank] = values;
    if (++arrived_ == size_) {
      result_ = slots_;
      arrived_ = 0;
      ++round_;
      changed_.notify_all();
    } else {
      changed_.wait(lock, [&] { return round_ != round; });
    }
    return result_;
  }
  int size_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::vector<std::vector<double>> slots_, result_;
  int arrived_ = 0;
  long round_ = 0;
};

// The means shared by 2 and 3 processes (MeanOptions::processes, here threads) equal one
// process's bit for bit: the shared sums run in path order whoever evaluates a path.
TEST(Means, SharedByProcessesEqualOneProcess) {
  const Collection c = MakeCollection();
  MeanOptions options = Serial();
  options.weights = {1.0, 2.0, 0.5};
  MeanReport one_report;
  const GeodesicMeanResult one = GeodesicMean(c.topology, c.shapes, 4, kMaterial, options, &one_report);
  ASSERT_TRUE(one_report.converged) << one_report.message;
  const Positions average = ElasticAverage(c.topology, c.shapes, kMaterial, options);
  for (int size : {2, 3}) {
    ThreadProcesses processes(size);
    std::vector<GeodesicMeanResult> results(size);
    std::vector<MeanReport> reports(size);
    std::vector<Positions> averages(size);
    std::vector<std::thread> threads;
    for (int rank = 0; rank < size; ++rank)
      threads.emplace_back([&, rank] {
        MeanOptions shared = options;
        shared.processes = processes.Group(rank);
        results[rank] = GeodesicMean(c.topology, c.shapes, 4, kMaterial, shared, &reports[rank]);
        averages[rank] = ElasticAverage(c.topology, c.shapes, kMaterial, shared);
      });
    for (std::thread& thread : threads) thread.join();
    for (int rank = 0; rank < size; ++rank) {
      SCOPED_TRACE(std::to_string(size) + " processes, rank " + std::to_string(rank));
      EXPECT_EQ(reports[rank].iterations, one_report.iterations);
      EXPECT_EQ(reports[rank].el_residual, one_report.el_residual);
      EXPECT_EQ(reports[rank].objective, one_report.objective);
      EXPECT_EQ((results[rank].mean - one.mean).cwiseAbs().maxCoeff(), 0.0);
      for (std::size_t i = 0; i < one.paths.size(); ++i)
        for (std::size_t k = 0; k < one.paths[i].size(); ++k)
          EXPECT_EQ((results[rank].paths[i][k] - one.paths[i][k]).cwiseAbs().maxCoeff(), 0.0) << i << " " << k;
      EXPECT_EQ((averages[rank] - average).cwiseAbs().maxCoeff(), 0.0);
    }
  }
}

TEST(Means, RejectBadInput) {
  const Collection c = MakeCollection();
  auto fails = [&](const std::vector<Positions>& shapes, const MeanOptions& options, const std::string& what) {
    try {
      ElasticAverage(c.topology, shapes, kMaterial, options);
      ADD_FAILURE() << "no error for " << what;
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
    }
  };
  fails({}, MeanOptions(), "no shapes");
  fails({c.shapes[0], Positions::Zero(5, 3)}, MeanOptions(), "has 5 vertices");
  MeanOptions options;
  options.weights = {1.0, -1.0};
  fails({c.shapes[0], c.shapes[1]}, options, ">= 0");
  options.weights = {0.0, 0.0};
  fails({c.shapes[0], c.shapes[1]}, options, "all zero");
  options.weights = {1.0};
  fails({c.shapes[0], c.shapes[1]}, options, "1 weights for 2 shapes");
  Positions bad = c.shapes[1];
  bad(3, 1) = std::nan("");
  fails({c.shapes[0], bad}, MeanOptions(), "non-finite");
  EXPECT_THROW(GeodesicMean(c.topology, c.shapes, 0, kMaterial), Error);
}

}  // namespace
}  // namespace shellspace
