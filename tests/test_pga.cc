// Principal geodesic analysis, projection and the saved model: exact properties (one
// geodesic gives one mode, all modes reconstruct the training shapes, the Gram matrix
// of independent products, weights as repetitions, rigid invariance), the model's
// round trip bit for bit, and one-line errors for bad input and bad model folders.
#include <array>
#include <atomic>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/extrapolation.h"
#include "shellspace/metric.h"
#include "shellspace/pga.h"
#include "shellspace/pga_model_io.h"
#include "shellspace/procedural.h"
#include "shellspace/transport.h"
#include "test_util.h"

namespace shellspace {
namespace {

Eigen::Map<const Eigen::VectorXd> Flat(const Positions& x) { return {x.data(), 3 * x.rows()}; }

// A 7 x 7 plate (64 vertices) bent and bumped in a few ways.
struct PgaTest : public ::testing::Test {
  void SetUp() override {
    const TriangleMesh plate = MakePlate(7, 7);
    topology = Topology::FromFaces(plate.faces, static_cast<int>(plate.vertices.rows()));
    flat = plate.vertices;
    collection = {BendPlate(flat, 0.5), BendPlate(flat, -0.3, 0.2), AddBump(flat, 0.08, 0.3),
                  BendPlate(AddBump(flat, -0.05, 0.4), 0.2, -0.15)};
    options.num_steps = 2;
  }
  Topology topology;
  Positions flat;
  std::vector<Positions> collection;
  Material material{1.0, 1.0, 1e-2};
  PgaOptions options;
};

TEST_F(PgaTest, ShapesOnOneGeodesicHaveOneMode) {
  // s(t) = Exp_m(t v): Log_m(s(t)) = t v up to the solvers' tolerances, so the
  // covariance has rank one with lambda_1 = sum_i a_i t_i^2 g_m(v, v). v is a
  // logarithm in PGA's aligned gauge (m + t v aligns onto m without moving for every t):
  // a rigid part would come back from the aligned logarithms only to first order.
  Path geodesic;
  Logarithm(topology, flat, BendPlate(flat, 0.5, 0.2), 2, material, InterpolationOptions(), nullptr, &geodesic);
  const Positions v = 0.6 * 2.0 * (RigidlyAligned(geodesic[1], flat, LumpedVertexAreas(topology, flat)) - flat);
  const std::vector<double> t = {-1.0, -0.5, 0.5, 1.0};
  std::vector<Positions> shapes;
  for (double ti : t) shapes.push_back(Exponential(topology, flat, ti * v, options.num_steps, material).back());
  options.weights = {1.0, 2.0, 3.0, 4.0};
  PgaReport report;
  const PgaModel model = PrincipalGeodesicAnalysis(topology, shapes, flat, material, options, &report);
  ASSERT_TRUE(report.converged) << report.message;
  const Eigen::SparseMatrix<double> metric = MetricMatrix(topology, flat, material);
  const double gvv = Flat(v).dot(metric * Flat(v));
  double expected = 0.0;
  for (int i = 0; i < 4; ++i) expected += options.weights[i] / 10.0 * t[i] * t[i] * gvv;
  EXPECT_NEAR(model.variances(0), expected, 1e-6 * expected);
  EXPECT_LT(model.variances(1), 1e-9 * model.variances(0));
  EXPECT_GT(model.ExplainedFractions()(0), 1.0 - 1e-9);
  // u_1 = +-v / |v|_g, up to the rigid part the alignment removed from the logarithms.
  const Eigen::VectorXd d =
      Flat(model.modes[0]) - Flat(v) / std::sqrt(gvv) * (Flat(model.modes[0]).dot(metric * Flat(v)) > 0 ? 1 : -1);
  EXPECT_LT(d.dot(metric * d), 1e-12);
  // One mode reconstructs every shape.
  for (int i = 0; i < 4; ++i) {
    const Projection p = Project(topology, model, shapes[i], 1);
    ASSERT_TRUE(p.converged) << p.message;
    EXPECT_NEAR(std::abs(p.coefficients(0)), std::abs(t[i]) * std::sqrt(gvv), 1e-6 * std::sqrt(gvv));
    EXPECT_LT(p.error, 1e-14) << i;
    EXPECT_LT(p.aligned_rms, 1e-7) << i;
  }
}

TEST_F(PgaTest, GramMatrixModesAndVariancesAgreeWithIndependentProducts) {
  options.weights = {1.0, 3.0, 2.0, 2.0};
  PgaReport report;
  const PgaModel model = PrincipalGeodesicAnalysis(topology, collection, flat, material, options, &report);
  ASSERT_TRUE(report.converged) << report.message;
  const int n = 4;
  // The metric from the other source (autodiff, 1/2 Hess_2 W), products entry by entry.
  const Eigen::SparseMatrix<double> g = MetricMatrix(topology, flat, material, HessianSource::kAutodiff);
  auto product = [&g](const Positions& a, const Positions& b) {
    double sum = 0.0;
    for (int col = 0; col < g.outerSize(); ++col)
      for (Eigen::SparseMatrix<double>::InnerIterator it(g, col); it; ++it)
        sum += a.data()[it.row()] * it.value() * b.data()[it.col()];
    return sum;
  };
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      EXPECT_NEAR(report.gram(i, j), product(report.logs[i], report.logs[j]),
                  1e-10 * report.gram.diagonal().maxCoeff());
  // g_m-orthonormal modes; lambda_j = sum_i a_i g_m(v_i, u_j)^2; the eigenvalues sum to
  // sum_i a_i g_m(v_i, v_i) (the trace of the covariance).
  ASSERT_EQ(model.num_modes(), n);
  double trace = 0.0;
  for (int i = 0; i < n; ++i) trace += model.weights[i] * report.gram(i, i);
  EXPECT_NEAR(model.variances.sum(), trace, 1e-12 * trace);
  for (int j = 0; j < model.num_modes(); ++j) {
    for (int k = 0; k < model.num_modes(); ++k)
      EXPECT_NEAR(product(model.modes[j], model.modes[k]), j == k ? 1.0 : 0.0, 1e-9);
    double lambda = 0.0;
    for (int i = 0; i < n; ++i) lambda += model.weights[i] * std::pow(product(report.logs[i], model.modes[j]), 2);
    EXPECT_NEAR(lambda, model.variances(j), 1e-10 * model.variances(0));
    if (j > 0) EXPECT_LE(model.variances(j), model.variances(j - 1));
  }
}

TEST_F(PgaTest, AllModesReconstructTheTrainingShapes) {
  const PgaModel model = PrincipalGeodesicAnalysis(topology, collection, BendPlate(flat, 0.1), material, options);
  ASSERT_EQ(model.num_modes(), 4);
  for (int i = 0; i < 4; ++i) {
    const Projection all = Project(topology, model, collection[i], 4);
    ASSERT_TRUE(all.converged) << all.message;
    EXPECT_LT(all.residual_norm, 1e-6 * all.log_norm);
    EXPECT_LT(all.error, 1e-14) << i;
    EXPECT_LT(all.aligned_rms, 1e-7) << i;
    // Fewer modes describe less and reconstruct worse.
    const Projection one = Project(topology, model, collection[i], 1);
    EXPECT_GT(one.residual_norm, all.residual_norm);
    EXPECT_GT(one.error, 1e3 * all.error);
  }
}

TEST_F(PgaTest, PrincipalGeodesicShapesHaveTheirCoordinatesInTheModel) {
  // Exp_m(t sigma_j u_j) projects back onto c = t sigma_j e_j: Log_m inverts Exp_m.
  const PgaModel model = PrincipalGeodesicAnalysis(topology, collection, BendPlate(flat, 0.1), material, options);
  const std::vector<double> multiples = {-1.5, 1.0};
  for (int j : {0, 2}) {
    bool converged = false;
    const std::vector<Positions> shapes =
        PrincipalGeodesic(topology, model, j, multiples, options.extrapolation, &converged);
    ASSERT_TRUE(converged);
    ASSERT_EQ(shapes.size(), 2u);
    const double sigma = std::sqrt(model.variances(j));
    for (int k = 0; k < 2; ++k) {
      const Projection p = Project(topology, model, shapes[k], model.num_modes());
      ASSERT_TRUE(p.converged) << p.message;
      for (int i = 0; i < model.num_modes(); ++i)
        EXPECT_NEAR(p.coefficients(i), i == j ? multiples[k] * sigma : 0.0, 1e-6 * sigma) << j << " " << k << " " << i;
      EXPECT_LT(p.error, 1e-14);
    }
  }
}

TEST_F(PgaTest, WeightsActAsRepetitionsAndZeroWeightsAsAbsence) {
  // Weights (2, 1) of (s_0, s_1) = equal weights of (s_0, s_0, s_1); weight 0 = absent.
  options.weights = {2.0, 1.0};
  const PgaModel weighted =
      PrincipalGeodesicAnalysis(topology, {collection[0], collection[1]}, flat, material, options);
  options.weights = {};
  const PgaModel repeated =
      PrincipalGeodesicAnalysis(topology, {collection[0], collection[0], collection[1]}, flat, material, options);
  options.weights = {2.0, 1.0, 0.0};
  const PgaModel zero =
      PrincipalGeodesicAnalysis(topology, {collection[0], collection[1], collection[2]}, flat, material, options);
  for (int j = 0; j < 2; ++j) {
    EXPECT_NEAR(repeated.variances(j), weighted.variances(j), 1e-10 * weighted.variances(0));
    EXPECT_NEAR(zero.variances(j), weighted.variances(j), 1e-10 * weighted.variances(0));
  }
  EXPECT_LT(repeated.variances(2), 1e-10 * weighted.variances(0));
  EXPECT_EQ(repeated.num_modes(), 2);
}

TEST_F(PgaTest, RigidMotionsOfTheInputsChangeNeitherVariancesNorModes) {
  std::mt19937 rng(7);
  std::vector<Positions> moved;
  for (const Positions& s : collection) moved.push_back(testing::RandomRigidMotion(s, &rng));
  const Positions base = BendPlate(flat, 0.1);
  const PgaModel model = PrincipalGeodesicAnalysis(topology, collection, base, material, options);
  const PgaModel model_moved = PrincipalGeodesicAnalysis(topology, moved, base, material, options);
  const Eigen::SparseMatrix<double> metric = MetricMatrix(topology, base, material);
  for (int j = 0; j < 4; ++j) {
    EXPECT_NEAR(model_moved.variances(j), model.variances(j), 1e-7 * model.variances(0));
    // Up to sign, in the metric and as vertex velocities (the aligned gauge).
    const double sign = Flat(model.modes[j]).dot(metric * Flat(model_moved.modes[j])) > 0 ? 1.0 : -1.0;
    const Positions d = model_moved.modes[j] - sign * model.modes[j];
    EXPECT_LT(std::sqrt(Flat(d).dot(metric * Flat(d))), 1e-5) << j;
    EXPECT_LT(d.rowwise().norm().maxCoeff(), 1e-4 * model.modes[j].rowwise().norm().maxCoeff()) << j;
  }
  // A projected shape's coordinates and errors do not see its placement either.
  const Positions shape = BendPlate(AddBump(flat, 0.04, 0.3), 0.3, 0.1);
  const Projection p = Project(topology, model, shape, 2);
  const Projection q = Project(topology, model, testing::RandomRigidMotion(shape, &rng), 2);
  ASSERT_TRUE(p.converged && q.converged);
  for (int j = 0; j < 2; ++j) EXPECT_NEAR(q.coefficients(j), p.coefficients(j), 1e-7 * p.log_norm) << j;
  EXPECT_NEAR(q.error, p.error, 1e-6 * p.error);
  EXPECT_NEAR(q.aligned_rms, p.aligned_rms, 1e-6 * p.aligned_rms);
}

TEST_F(PgaTest, ConcurrentLogarithmsGiveTheSameModelBitForBit) {
  // 1, 2 and 4 workers (one solver thread each): each geodesic is solved the same way
  // whichever worker and Newton structure it gets.
  std::vector<PgaModel> models;
  std::vector<int> workers;
  for (int threads : {1, 2, 4}) {
    options.num_threads = threads;
    PgaReport report;
    models.push_back(PrincipalGeodesicAnalysis(topology, collection, flat, material, options, &report));
    workers.push_back(report.workers);
  }
  EXPECT_EQ(workers, (std::vector<int>{1, 2, 4}));
  for (int k = 1; k < 3; ++k) {
    EXPECT_EQ(std::memcmp(models[k].variances.data(), models[0].variances.data(), sizeof(double) * 4), 0) << k;
    for (int j = 0; j < 4; ++j)
      EXPECT_EQ(std::memcmp(models[k].modes[j].data(), models[0].modes[j].data(),
                            sizeof(double) * models[0].modes[j].size()),
                0)
          << k << " " << j;
  }
}

TEST_F(PgaTest, CancellingAfterOneLogarithmThrowsAndAPredicateThatNeverCancelsChangesNoBit) {
  options.num_threads = 1;
  const PgaModel plain = PrincipalGeodesicAnalysis(topology, collection, flat, material, options);
  options.cancelled = [] { return false; };
  const PgaModel watched = PrincipalGeodesicAnalysis(topology, collection, flat, material, options);
  EXPECT_TRUE(plain.variances == watched.variances);
  for (int j = 0; j < plain.num_modes(); ++j) EXPECT_TRUE(plain.modes[j] == watched.modes[j]) << j;

  std::atomic<int> done{0};
  options.progress = [&done](int, int, const std::string&) { ++done; };
  options.cancelled = [&done] { return done >= 1; };
  EXPECT_THROW(PrincipalGeodesicAnalysis(topology, collection, flat, material, options), Cancelled);
  EXPECT_EQ(done, 1);

  // The pipeline: a cancel at the mean's first iteration stops before any logarithm.
  done = 0;
  GeodesicPgaOptions pipeline;
  pipeline.pga = options;
  pipeline.pga.cancelled = [] { return true; };
  EXPECT_THROW(GeodesicPga(topology, collection, material, pipeline), Cancelled);
  EXPECT_EQ(done, 0);
}

TEST_F(PgaTest, WarmStartsReachTheSameLogarithms) {
  PgaReport cold;
  const PgaModel model = PrincipalGeodesicAnalysis(topology, collection, flat, material, options, &cold);
  // The geodesics m -> s_i perturbed: a start near, not at, the solution.
  std::mt19937 rng(3);
  for (int i = 0; i < 4; ++i) {
    Path guess;
    ModelLogarithm(topology, model, collection[i], options.interpolation, nullptr, &guess);
    guess[1] = testing::Perturb(guess[1], 1e-3, &rng);
    options.warm_starts.push_back(guess);
  }
  PgaReport warm;
  const PgaModel warm_model = PrincipalGeodesicAnalysis(topology, collection, flat, material, options, &warm);
  ASSERT_TRUE(warm.converged) << warm.message;
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(warm.logarithms[i].warm_started);
    EXPECT_NEAR(warm.gram(i, i), cold.gram(i, i), 1e-8 * cold.gram(i, i));
  }
  for (int j = 0; j < 4; ++j) EXPECT_NEAR(warm_model.variances(j), model.variances(j), 1e-8 * model.variances(0));
}

TEST_F(PgaTest, AtTheGeodesicMeanTheLogarithmsNearlyCancelAndWarmStartsAgree) {
  GeodesicPgaOptions options_mean;
  options_mean.pga = options;
  options_mean.pga.weights = {1.0, 2.0, 1.0, 1.0};
  const GeodesicPgaResult warm = GeodesicPga(topology, collection, material, options_mean);
  ASSERT_TRUE(warm.converged) << warm.message;
  options_mean.warm_start_from_mean = false;
  const GeodesicPgaResult cold = GeodesicPga(topology, collection, material, options_mean);
  ASSERT_TRUE(cold.converged) << cold.message;
  // n - 1 modes. The n-th eigenvalue and sum_i a_i v_i are what the discrete mean's
  // optimality leaves (its paths end in W[., m], the logarithms start with W[m, .]):
  // a time-discretization error of second order, 4 times smaller with twice the steps.
  EXPECT_EQ(warm.model.num_modes(), 3);
  auto residuals = [&](const GeodesicPgaResult& r) {
    Eigen::VectorXd sum = Eigen::VectorXd::Zero(3 * topology.num_vertices);
    for (int i = 0; i < 4; ++i) sum += r.model.weights[i] * Flat(r.report.logs[i]);
    const Eigen::SparseMatrix<double> metric = MetricMatrix(topology, r.model.mean, material);
    return std::array<double, 2>{r.model.variances(3) / r.model.variances(0),
                                 sum.dot(metric * sum) / r.model.variances.sum()};
  };
  options_mean.pga.num_steps = 4;
  const std::array<double, 2> k2 = residuals(warm),
                              k4 = residuals(GeodesicPga(topology, collection, material, options_mean));
  EXPECT_LT(k2[0], 1e-2);
  for (int q = 0; q < 2; ++q) {
    EXPECT_GT(k2[q] / k4[q], 3.5) << q;
    EXPECT_LT(k2[q] / k4[q], 4.5) << q;
  }
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(warm.report.logarithms[i].warm_started);
    EXPECT_NEAR(warm.report.gram(i, i), cold.report.gram(i, i), 1e-7 * cold.report.gram(i, i));
  }
  for (int j = 0; j < 4; ++j)
    EXPECT_NEAR(warm.model.variances(j), cold.model.variances(j), 1e-7 * cold.model.variances(0));
  // A zero weight: the mean has no path to that shape, its logarithm starts cold.
  options_mean.warm_start_from_mean = true;
  options_mean.pga.num_steps = 2;
  options_mean.pga.weights = {1.0, 1.0, 0.0, 1.0};
  const GeodesicPgaResult zero = GeodesicPga(topology, collection, material, options_mean);
  ASSERT_TRUE(zero.converged) << zero.message;
  for (int i = 0; i < 4; ++i) EXPECT_EQ(zero.report.logarithms[i].warm_started, i != 2) << i;
}

// Same size and the same bytes (contiguous dense matrices).
template <typename Matrix>
bool SameBits(const Matrix& a, const Matrix& b) {
  return a.rows() == b.rows() && a.cols() == b.cols() &&
         std::memcmp(a.data(), b.data(), sizeof(double) * a.size()) == 0;
}

TEST_F(PgaTest, SavedModelReloadsBitForBit) {
  options.weights = {0.1, 0.2, 0.3, 0.7};
  options.num_steps = 3;
  options.fixed.mask.assign(topology.num_vertices, false);
  options.fixed.mask[0] = options.fixed.mask[5] = true;
  const PgaModel model = PrincipalGeodesicAnalysis(topology, collection, BendPlate(flat, 0.1), material, options);
  const std::string dir = testing::TempDir() + "/model";
  SaveModel(dir, model);
  const PgaModel loaded = LoadModel(dir);
  EXPECT_TRUE(SameBits(loaded.mean, model.mean));
  EXPECT_TRUE((loaded.faces.array() == model.faces.array()).all());
  EXPECT_TRUE(SameBits(loaded.variances, model.variances));
  ASSERT_EQ(loaded.num_modes(), model.num_modes());
  for (int j = 0; j < model.num_modes(); ++j) EXPECT_TRUE(SameBits(loaded.modes[j], model.modes[j])) << j;
  ASSERT_EQ(loaded.weights.size(), model.weights.size());
  for (size_t i = 0; i < model.weights.size(); ++i)
    EXPECT_EQ(std::memcmp(&loaded.weights[i], &model.weights[i], sizeof(double)), 0);
  EXPECT_EQ(loaded.fixed, model.fixed);
  EXPECT_EQ(loaded.num_steps, 3);
  EXPECT_EQ(std::memcmp(&loaded.material, &model.material, sizeof(Material)), 0);
  // Saving the loaded model writes the same bytes.
  const std::string again = testing::TempDir() + "/model";
  SaveModel(again, loaded);
  for (const char* file : {"model.json", "mean.ply", "modes.bin"})
    EXPECT_EQ(testing::ReadFile(again + "/" + file), testing::ReadFile(dir + "/" + file)) << file;
}

void ExpectOneLineError(const std::function<void()>& f, const std::string& part) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one containing '" << part << "'";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(part), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

TEST_F(PgaTest, BadModelFoldersGiveOneLineErrors) {
  const PgaModel model = PrincipalGeodesicAnalysis(topology, {collection[0], collection[1]}, flat, material, options);
  const std::string dir = testing::TempDir();
  ExpectOneLineError([&] { LoadModel(dir + "/absent"); }, "no such model folder");
  ExpectOneLineError([&] { LoadModel(dir); }, "no model.json");
  SaveModel(dir + "/m", model);
  const std::string bytes = testing::ReadFile(dir + "/m/modes.bin");
  std::ofstream(dir + "/m/modes.bin", std::ios::binary) << bytes.substr(0, bytes.size() - 8);
  ExpectOneLineError([&] { LoadModel(dir + "/m"); }, "modes.bin: truncated");
  std::filesystem::remove(dir + "/m/modes.bin");
  ExpectOneLineError([&] { LoadModel(dir + "/m"); }, "modes.bin: cannot open");
  std::ofstream(dir + "/m/model.json") << "{\"format\": \"shellspace-pga-model\", \"version\": 1, \"vertices\": 3}";
  ExpectOneLineError([&] { LoadModel(dir + "/m"); }, "model.json: malformed model");
  std::ofstream(dir + "/m/model.json") << "{not json";
  ExpectOneLineError([&] { LoadModel(dir + "/m"); }, "model.json: malformed JSON");
  std::ofstream(dir + "/m/model.json") << "{\"format\": \"something else\"}";
  ExpectOneLineError([&] { LoadModel(dir + "/m"); }, "not a PGA model");
}

TEST_F(PgaTest, BadInputGivesOneLineErrors) {
  ExpectOneLineError([&] { PrincipalGeodesicAnalysis(topology, {collection[0]}, flat, material, options); },
                     "at least 2 shapes");
  const Positions fewer = collection[1].topRows(10);
  ExpectOneLineError(
      [&] {
        PrincipalGeodesicAnalysis(topology, {collection[0], fewer}, flat, material, options);
      },
      "shape 1 has 10 vertices");
  options.weights = {1.0, -1.0};
  ExpectOneLineError(
      [&] {
        PrincipalGeodesicAnalysis(topology, {collection[0], collection[1]}, flat, material, options);
      },
      ">= 0");
  options.weights = {1.0};
  ExpectOneLineError(
      [&] {
        PrincipalGeodesicAnalysis(topology, {collection[0], collection[1]}, flat, material, options);
      },
      "1 weights for 2 shapes");
  options.weights = {};
  options.warm_starts = {Path(2, flat), Path(2, flat)};
  ExpectOneLineError(
      [&] {
        PrincipalGeodesicAnalysis(topology, {collection[0], collection[1]}, flat, material, options);
      },
      "warm start has 2 shapes for K + 1 = 3");
  options.warm_starts = {};
  options.max_modes = 1;
  const PgaModel model = PrincipalGeodesicAnalysis(topology, {collection[0], collection[1]}, flat, material, options);
  EXPECT_EQ(model.num_modes(), 1);
  ExpectOneLineError([&] { Project(topology, model, collection[2], 2); }, "1 <= J <= 1");
  ExpectOneLineError([&] { Project(topology, model, collection[2], 0); }, "got J = 0");
  const TriangleMesh other = MakePlate(7, 7);
  Faces flipped = other.faces;
  flipped.row(0) = other.faces.row(1);
  flipped.row(1) = other.faces.row(0);
  const Topology reordered = Topology::FromFaces(flipped, topology.num_vertices);
  ExpectOneLineError([&] { Project(reordered, model, collection[2], 1); }, "connectivity is not the model's");
}

}  // namespace
}  // namespace shellspace
