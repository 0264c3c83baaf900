// The embedding API (shellspace/embedding.h): energies equal ElasticEnergy, the
// energy command and the path energy; gradients equal the hand-derived reference in
// every variable mode; subsets partition the energy and carry exactly the energy
// change of their vertices; removal restores the user's problem; loss functions
// reweight; errors add nothing; separate problems in separate threads.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <memory>
#include <random>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <vector>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/embedding.h"
#include "shellspace/path_energy.h"
#include "shellspace/reference.h"
#include "shellspace/shape.h"
#include "test_util.h"

#ifdef SHELLSPACE_TOOL
#include <nlohmann/json.hpp>
#endif

namespace shellspace {
namespace {

const Material kMaterial{1.0, 1.0, 0.01};

struct Pair {
  Shape shape;
  Positions deformed;
};

Pair LoadPair(const std::string& a, const std::string& b) {
  Pair p{LoadShape(testing::DataPath(a)), {}};
  p.deformed = LoadCompatiblePositions(testing::DataPath(b), p.shape.topology);
  return p;
}

double Cost(ceres::Problem* problem) {
  double cost = 0.0;
  problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, nullptr);
  return cost;
}

void ExpectSplitNear(const EnergySplit& a, const EnergySplit& b, double rel) {
  EXPECT_NEAR(a.membrane, b.membrane, rel * std::abs(b.total));
  EXPECT_NEAR(a.bending, b.bending, rel * std::abs(b.total));
  EXPECT_NEAR(a.total, b.total, rel * std::abs(b.total));
}

const ShapeVariables kAllModes[] = {ShapeVariables::kDeformed, ShapeVariables::kUndeformed, ShapeVariables::kBoth};

TEST(Embedding, ElasticTermsEqualElasticEnergy) {
  for (const auto& names : {std::pair<std::string, std::string>{"plate.obj", "plate_rolled.obj"},
                            {"cylinder.obj", "cylinder_twisted.obj"}}) {
    Pair p = LoadPair(names.first, names.second);
    const EnergySplit expected = ElasticEnergy(p.shape.topology, p.shape.positions, p.deformed, kMaterial);
    ASSERT_GT(expected.membrane, 0.0);
    ASSERT_GT(expected.bending, 0.0);
    for (ShapeVariables mode : kAllModes) {
      for (double weight : {1.0, 2.5}) {
        ceres::Problem problem;
        ElasticTermsOptions options;
        options.variables = mode;
        options.weight = weight;
        const ElasticTerms terms =
            AddElasticTerms(&problem, p.shape.topology, p.shape.positions.data(), p.deformed.data(), kMaterial, options);
        EXPECT_EQ(static_cast<int>(terms.blocks.membrane.size()), p.shape.topology.num_faces());
        EXPECT_EQ(terms.blocks.bending.size(), p.shape.topology.hinges.size());
        const ElasticTermsValue value = EvaluateElasticTerms(problem, terms);
        ExpectSplitNear(value.energy, expected, 1e-12);
        EXPECT_NEAR(value.cost.total, weight * expected.total, 1e-12 * weight * expected.total);
        EXPECT_NEAR(Cost(&problem), weight * expected.total, 1e-12 * weight * expected.total) << names.first;
        // Data shapes are not in the problem at all.
        const int m = p.shape.topology.num_vertices;
        EXPECT_EQ(problem.NumParameterBlocks(), mode == ShapeVariables::kBoth ? 2 * m : m);
        EXPECT_EQ(problem.HasParameterBlock(p.shape.positions.data()), mode != ShapeVariables::kDeformed);
        EXPECT_EQ(problem.HasParameterBlock(p.deformed.data()), mode != ShapeVariables::kUndeformed);
      }
    }
  }
}

#ifdef SHELLSPACE_TOOL
TEST(Embedding, EqualsTheEnergyCommand) {
  const std::string a = testing::DataPath("plate.obj"), b = testing::DataPath("plate_bent.obj");
  const std::string out = testing::TempDir() + "/energy.json";
  const std::string command = std::string(SHELLSPACE_TOOL) + " energy " + a + " " + b +
                              " --bending-weight 0.01 --json > " + out;
  const int status = std::system(command.c_str());
  ASSERT_EQ(WEXITSTATUS(status), 0) << command;
  std::ifstream in(out);
  const nlohmann::json j = nlohmann::json::parse(std::string(std::istreambuf_iterator<char>(in), {}));
  Pair p = LoadPair("plate.obj", "plate_bent.obj");
  for (ShapeVariables mode : kAllModes) {
    ceres::Problem problem;
    ElasticTermsOptions options;
    options.variables = mode;
    const ElasticTerms terms =
        AddElasticTerms(&problem, p.shape.topology, p.shape.positions.data(), p.deformed.data(), kMaterial, options);
    const EnergySplit w = EvaluateElasticTerms(problem, terms).energy;
    const double total = j.at("total").get<double>();
    EXPECT_NEAR(w.membrane, j.at("membrane").get<double>(), 1e-12 * total);
    EXPECT_NEAR(w.bending, j.at("bending").get<double>(), 1e-12 * total);
    EXPECT_NEAR(w.total, total, 1e-12 * total);
    EXPECT_NEAR(Cost(&problem), total, 1e-12 * total);
  }
}
#endif

// Ceres' gradient of the terms' cost, in vertex-major order of one shape.
Eigen::VectorXd Gradient(ceres::Problem* problem, double* shape, int num_vertices) {
  ceres::Problem::EvaluateOptions options;
  for (int v = 0; v < num_vertices; ++v) options.parameter_blocks.push_back(shape + 3 * v);
  std::vector<double> gradient;
  double cost = 0.0;
  problem->Evaluate(options, &cost, nullptr, &gradient, nullptr);
  return Eigen::Map<Eigen::VectorXd>(gradient.data(), gradient.size());
}

TEST(Embedding, GradientsEqualTheHandDerivedReference) {
  Pair p = LoadPair("plate.obj", "plate_bent.obj");
  std::mt19937 rng(7);
  Positions x = testing::Perturb(p.shape.positions, 5e-3, &rng), y = testing::Perturb(p.deformed, 5e-3, &rng);
  const reference::Derivatives ref = reference::ElasticEnergyDerivatives(
      p.shape.topology, x, y, kMaterial, reference::Selection{true, true, true, false});
  const int m = p.shape.topology.num_vertices;
  const double scale = std::max(ref.grad_undeformed.lpNorm<Eigen::Infinity>(), ref.grad_deformed.lpNorm<Eigen::Infinity>());
  for (ShapeVariables mode : kAllModes) {
    ceres::Problem problem;
    ElasticTermsOptions options;
    options.variables = mode;
    options.weight = 3.0;
    AddElasticTerms(&problem, p.shape.topology, x.data(), y.data(), kMaterial, options);
    if (mode != ShapeVariables::kDeformed) {
      EXPECT_LT((Gradient(&problem, x.data(), m) - 3.0 * ref.grad_undeformed).lpNorm<Eigen::Infinity>(), 1e-9 * scale);
    }
    if (mode != ShapeVariables::kUndeformed) {
      EXPECT_LT((Gradient(&problem, y.data(), m) - 3.0 * ref.grad_deformed).lpNorm<Eigen::Infinity>(), 1e-9 * scale);
    }
  }
}

TEST(Embedding, SubsetsPartitionTheEnergy) {
  Pair p = LoadPair("cylinder.obj", "cylinder_twisted.obj");
  const Topology& t = p.shape.topology;
  ElasticTermsOptions a, b;
  a.faces.emplace();
  b.faces.emplace();
  a.hinges.emplace();
  b.hinges.emplace();
  for (int f = 0; f < t.num_faces(); ++f) (f % 3 == 0 ? *a.faces : *b.faces).push_back(f);
  for (int h = 0; h < static_cast<int>(t.hinges.size()); ++h) (h < 100 ? *a.hinges : *b.hinges).push_back(h);
  ceres::Problem problem;
  const ElasticTerms ta = AddElasticTerms(&problem, t, p.shape.positions.data(), p.deformed.data(), kMaterial, a);
  const ElasticTerms tb = AddElasticTerms(&problem, t, p.shape.positions.data(), p.deformed.data(), kMaterial, b);
  EXPECT_EQ(ta.faces, *a.faces);
  EXPECT_EQ(tb.hinges, *b.hinges);
  const EnergySplit wa = EvaluateElasticTerms(problem, ta).energy, wb = EvaluateElasticTerms(problem, tb).energy;
  const EnergySplit w = ElasticEnergy(t, p.shape.positions, p.deformed, kMaterial);
  EXPECT_GT(wa.membrane, 0.0);
  EXPECT_GT(wb.membrane, 0.0);
  EXPECT_GT(wa.bending, 0.0);
  EXPECT_GT(wb.bending, 0.0);
  EXPECT_NEAR(wa.membrane + wb.membrane, w.membrane, 1e-12 * w.total);
  EXPECT_NEAR(wa.bending + wb.bending, w.bending, 1e-12 * w.total);
  EXPECT_NEAR(Cost(&problem), w.total, 1e-12 * w.total);
  // An empty list adds no block of that term.
  ElasticTermsOptions none;
  none.faces.emplace();
  const ElasticTerms tn = AddElasticTerms(&problem, t, p.shape.positions.data(), p.deformed.data(), kMaterial, none);
  EXPECT_TRUE(tn.blocks.membrane.empty());
  EXPECT_EQ(tn.blocks.bending.size(), t.hinges.size());
}

TEST(Embedding, ElementsTouchingVerticesCarryTheirEnergyChange) {
  Pair p = LoadPair("plate.obj", "plate_bent.obj");
  const Topology& t = p.shape.topology;
  std::vector<bool> region(t.num_vertices, false);
  for (int v = 0; v < t.num_vertices; ++v) region[v] = p.shape.positions(v, 0) < 0.3 && p.shape.positions(v, 1) > 0.5;
  const ElementSubset subset = ElementsTouchingVertices(t, region);
  // Exactly the elements with a vertex in the region.
  size_t faces = 0, hinges = 0;
  for (int f = 0; f < t.num_faces(); ++f) faces += region[t.faces(f, 0)] || region[t.faces(f, 1)] || region[t.faces(f, 2)];
  for (const Hinge& h : t.hinges) hinges += region[h.i] || region[h.j] || region[h.k] || region[h.l];
  EXPECT_EQ(subset.faces.size(), faces);
  EXPECT_EQ(subset.hinges.size(), hinges);
  ASSERT_GT(faces, 0u);
  ASSERT_LT(faces, static_cast<size_t>(t.num_faces()));
  // Moving only region vertices changes W by exactly the change of the subset's terms.
  std::mt19937 rng(3);
  Positions moved = testing::Perturb(p.deformed, 2e-2, &rng);
  for (int v = 0; v < t.num_vertices; ++v)
    if (!region[v]) moved.row(v) = p.deformed.row(v);
  ElasticTermsOptions options;
  options.variables = ShapeVariables::kDeformed;
  options.faces = subset.faces;
  options.hinges = subset.hinges;
  ceres::Problem problem;
  Positions y = p.deformed;
  const ElasticTerms terms = AddElasticTerms(&problem, t, p.shape.positions.data(), y.data(), kMaterial, options);
  const double before = EvaluateElasticTerms(problem, terms).energy.total;
  y = moved;  // same memory, new values
  const double after = EvaluateElasticTerms(problem, terms).energy.total;
  const double full_change = ElasticEnergy(t, p.shape.positions, moved, kMaterial).total -
                             ElasticEnergy(t, p.shape.positions, p.deformed, kMaterial).total;
  ASSERT_GT(std::abs(full_change), 1e-6);
  EXPECT_NEAR(after - before, full_change, 1e-10 * std::abs(full_change) + 1e-13);
  EXPECT_THROW(ElementsTouchingVertices(t, std::vector<bool>(3, true)), Error);
}

// The user's problem before and after.
struct ProblemState {
  int residual_blocks, parameter_blocks, parameters, residuals;
  double cost;
  std::vector<double> gradient;
};
ProblemState State(ceres::Problem* problem) {
  ProblemState s{problem->NumResidualBlocks(), problem->NumParameterBlocks(), problem->NumParameters(),
                 problem->NumResiduals(), 0.0, {}};
  problem->Evaluate(ceres::Problem::EvaluateOptions(), &s.cost, nullptr, &s.gradient, nullptr);
  return s;
}

struct Anchor {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int c = 0; c < 3; ++c) r[c] = x[c] - T(0.1 * (c + 1));
    return true;
  }
};

TEST(Embedding, RemovingTheTermsRestoresTheProblem) {
  for (bool fast_removal : {false, true}) {
    Pair p = LoadPair("plate.obj", "plate_rolled.obj");
    const Topology& t = p.shape.topology;
    Positions s1 = Blend(p.shape.positions, p.deformed, 0.5);
    ceres::Problem::Options problem_options;
    problem_options.enable_fast_removal = fast_removal;
    ceres::Problem problem(problem_options);
    // The user's own blocks: anchors on some vertices of the deformed shape, one of them
    // constant, and an unrelated parameter.
    double other[2] = {1.0, 2.0};
    for (int v : {0, 20, 220, 440})
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<Anchor, 3, 3>(new Anchor), new ceres::HuberLoss(0.5),
                               p.deformed.data() + 3 * v);
    problem.SetParameterBlockConstant(p.deformed.data() + 3 * 20);
    problem.AddParameterBlock(other, 2);
    problem.SetParameterLowerBound(p.deformed.data(), 2, -5.0);
    const ProblemState before = State(&problem);

    ElasticTermsOptions options;  // both shapes variable: adds all their vertex blocks
    const ElasticTerms elastic =
        AddElasticTerms(&problem, t, p.shape.positions.data(), p.deformed.data(), kMaterial, options);
    EXPECT_EQ(elastic.new_parameter_blocks.size(), static_cast<size_t>(2 * t.num_vertices - 4));
    PathTermsOptions path_options;
    path_options.variable = {false, true, true};
    path_options.faces = ElementsTouchingVertices(t, std::vector<bool>(t.num_vertices, true)).faces;
    const PathTerms path =
        AddPathTerms(&problem, t, {p.shape.positions.data(), s1.data(), p.deformed.data()}, kMaterial, path_options);
    ASSERT_GT(problem.NumResidualBlocks(), before.residual_blocks + 2 * t.num_faces());
    // Last added, first removed (the path reuses vertex blocks the elastic terms added).
    RemoveTerms(&problem, path);
    RemoveTerms(&problem, elastic);
    const ProblemState after = State(&problem);
    EXPECT_EQ(after.residual_blocks, before.residual_blocks);
    EXPECT_EQ(after.parameter_blocks, before.parameter_blocks);
    EXPECT_EQ(after.parameters, before.parameters);
    EXPECT_EQ(after.residuals, before.residuals);
    EXPECT_DOUBLE_EQ(after.cost, before.cost);
    ASSERT_EQ(after.gradient.size(), before.gradient.size());
    for (size_t i = 0; i < after.gradient.size(); ++i) EXPECT_DOUBLE_EQ(after.gradient[i], before.gradient[i]);
    EXPECT_TRUE(problem.IsParameterBlockConstant(p.deformed.data() + 3 * 20));
    EXPECT_EQ(problem.GetParameterLowerBound(p.deformed.data(), 2), -5.0);
    EXPECT_TRUE(problem.HasParameterBlock(other));
    EXPECT_FALSE(problem.HasParameterBlock(s1.data()));
  }
}

TEST(Embedding, LossFunctionsReweightATerm) {
  Pair p = LoadPair("plate.obj", "plate_bent.obj");
  ceres::Problem problem;  // takes ownership of the wrapper (deleted with its last block)
  auto* membrane_weight = new ceres::LossFunctionWrapper(new ceres::ScaledLoss(nullptr, 0.25, ceres::TAKE_OWNERSHIP),
                                                         ceres::TAKE_OWNERSHIP);
  ElasticTermsOptions options;
  options.variables = ShapeVariables::kDeformed;
  options.membrane_loss = membrane_weight;
  const ElasticTerms terms =
      AddElasticTerms(&problem, p.shape.topology, p.shape.positions.data(), p.deformed.data(), kMaterial, options);
  const EnergySplit w = ElasticEnergy(p.shape.topology, p.shape.positions, p.deformed, kMaterial);
  ElasticTermsValue value = EvaluateElasticTerms(problem, terms);
  ExpectSplitNear(value.energy, w, 1e-12);  // the energy ignores the loss
  EXPECT_NEAR(value.cost.membrane, 0.25 * w.membrane, 1e-12 * w.total);
  EXPECT_NEAR(value.cost.bending, w.bending, 1e-12 * w.total);
  EXPECT_NEAR(Cost(&problem), value.cost.total, 1e-12 * w.total);
  membrane_weight->Reset(new ceres::ScaledLoss(nullptr, 4.0, ceres::TAKE_OWNERSHIP), ceres::TAKE_OWNERSHIP);
  value = EvaluateElasticTerms(problem, terms);
  EXPECT_NEAR(value.cost.membrane, 4.0 * w.membrane, 1e-12 * w.total);
  EXPECT_NEAR(Cost(&problem), 4.0 * w.membrane + w.bending, 1e-12 * w.total);
  RemoveTerms(&problem, terms);  // deletes the wrapper through the problem
  EXPECT_EQ(problem.NumResidualBlocks(), 0);
  EXPECT_EQ(problem.NumParameterBlocks(), 0);
}

TEST(Embedding, PathTermsEqualThePathEnergy) {
  Pair p = LoadPair("plate.obj", "plate_bent.obj");
  const Topology& t = p.shape.topology;
  std::mt19937 rng(11);
  Path path = {p.shape.positions, testing::Perturb(Blend(p.shape.positions, p.deformed, 1.0 / 3), 1e-3, &rng),
               testing::Perturb(Blend(p.shape.positions, p.deformed, 2.0 / 3), 1e-3, &rng), p.deformed};
  const PathEnergySummary expected = EvaluatePathEnergy(t, path, kMaterial);
  std::vector<double*> shapes;
  for (Positions& s : path) shapes.push_back(s.data());
  for (const std::vector<bool>& variable : {std::vector<bool>{}, std::vector<bool>(4, true)}) {
    ceres::Problem problem;
    PathTermsOptions options;
    options.variable = variable;
    const PathTerms terms = AddPathTerms(&problem, t, shapes, kMaterial, options);
    ASSERT_EQ(terms.steps.size(), 3u);
    const PathEnergySummary summary = EvaluatePathTerms(problem, terms);
    EXPECT_NEAR(summary.energy, expected.energy, 1e-12 * expected.energy);
    EXPECT_NEAR(summary.length, expected.length, 1e-12 * expected.length);
    for (int k = 0; k < 3; ++k) ExpectSplitNear(summary.steps[k], expected.steps[k], 1e-12);
    EXPECT_NEAR(Cost(&problem), expected.energy, 1e-12 * expected.energy);
    EXPECT_EQ(problem.NumParameterBlocks(), (variable.empty() ? 2 : 4) * t.num_vertices);
  }
  // The interpolation problem of path_energy.h has the same cost.
  ceres::Problem reference_problem;
  PathEnergyOptions reference_options;
  reference_options.remove_gauge = false;
  AddPathEnergy(&reference_problem, t, &path, kMaterial, reference_options);
  EXPECT_NEAR(Cost(&reference_problem), expected.energy, 1e-12 * expected.energy);
}

TEST(Embedding, BadInputThrowsAndAddsNothing) {
  Pair p = LoadPair("plate.obj", "plate_rolled.obj");
  const Topology& t = p.shape.topology;
  double* x = p.shape.positions.data();
  double* y = p.deformed.data();
  ceres::Problem problem;
  auto expect_throw = [&](ElasticTermsOptions options) {
    EXPECT_THROW(AddElasticTerms(&problem, t, x, y, kMaterial, options), Error);
  };
  ElasticTermsOptions o;
  o.faces = std::vector<int>{0, t.num_faces()};
  expect_throw(o);
  o.faces = std::vector<int>{3, 5, 3};
  expect_throw(o);
  o.faces.reset();
  o.hinges = std::vector<int>{-1};
  expect_throw(o);
  o.hinges.reset();
  o.weight = 0.0;
  expect_throw(o);
  EXPECT_THROW(AddElasticTerms(&problem, t, nullptr, y, kMaterial), Error);
  EXPECT_THROW(AddElasticTerms(&problem, t, x, y, Material{-1.0, 1.0, 0.0}), Error);
  PathTermsOptions po;
  po.variable = {true, false, false};  // step 2 joins two data shapes
  Positions mid = p.deformed;
  EXPECT_THROW(AddPathTerms(&problem, t, {x, mid.data(), y}, kMaterial, po), Error);
  po.variable = {true, true};
  EXPECT_THROW(AddPathTerms(&problem, t, {x, mid.data(), y}, kMaterial, po), Error);
  EXPECT_THROW(AddPathTerms(&problem, t, {x}, kMaterial), Error);
  EXPECT_EQ(problem.NumResidualBlocks(), 0);
  EXPECT_EQ(problem.NumParameterBlocks(), 0);
  // The shape as one block of 3m doubles is not per-vertex blocks.
  problem.AddParameterBlock(y, 3 * t.num_vertices);
  ElasticTermsOptions deformed;
  deformed.variables = ShapeVariables::kDeformed;
  expect_throw(deformed);
  EXPECT_EQ(problem.NumResidualBlocks(), 0);
}

TEST(Embedding, SeparateProblemsInSeparateThreads) {
  const Pair p = LoadPair("cylinder.obj", "cylinder_twisted.obj");
  auto build_and_evaluate = [&p](double* cost) {
    Positions x = p.shape.positions, y = p.deformed;
    ceres::Problem problem;
    AddElasticTerms(&problem, p.shape.topology, x.data(), y.data(), kMaterial);
    *cost = Cost(&problem);
  };
  double serial = 0.0, parallel[2] = {0.0, 0.0};
  build_and_evaluate(&serial);
  std::thread a(build_and_evaluate, &parallel[0]), b(build_and_evaluate, &parallel[1]);
  a.join();
  b.join();
  EXPECT_EQ(parallel[0], serial);
  EXPECT_EQ(parallel[1], serial);
}

}  // namespace
}  // namespace shellspace
