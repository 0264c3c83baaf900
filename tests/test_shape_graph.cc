// The energy over a graph of shapes (src/model/shape_graph.h) and its Newton problem
// (src/solvers/path_newton.h) on a graph that is not a path: two chains that end in one
// shared shape, as in the geodesic mean. Energy against the sum of its segments,
// gradient against finite differences of the energy, Hessian against finite
// differences of the gradient.
#include <random>

#include <gtest/gtest.h>

#include "shellspace/elastic_energy.h"
#include "shellspace/gauge.h"
#include "shellspace/procedural.h"
#include "model/shape_graph.h"
#include "solvers/path_newton.h"
#include "test_util.h"

namespace shellspace {
namespace {

using internal::ShapeGraph;
using internal::ShapeSegment;

TEST(ShapeGraph, ChainIsThePath) {
  const ShapeGraph chain = ShapeGraph::Chain(4);
  EXPECT_EQ(chain.num_shapes(), 5);
  ASSERT_EQ(chain.num_blocks(), 3);
  EXPECT_EQ(chain.block(0), -1);
  EXPECT_EQ(chain.block(4), -1);
  EXPECT_EQ(chain.shape(1), 2);
  ASSERT_EQ(chain.segments().size(), 4u);
  EXPECT_EQ(chain.segments()[3], (ShapeSegment{3, 4, 4.0}));
  EXPECT_TRUE(chain.lower_neighbours(0).empty());
  EXPECT_EQ(chain.lower_neighbours(2), std::vector<int>{1});
  EXPECT_THROW(ShapeGraph::Chain(1), Error);
}

TEST(ShapeGraph, RejectsMalformedGraphs) {
  EXPECT_THROW(ShapeGraph(2, {1, 1}, {{0, 1, 1.0}}), Error);           // a free shape twice
  EXPECT_THROW(ShapeGraph(2, {1}, {{1, 1, 1.0}}), Error);              // a loop
  EXPECT_THROW(ShapeGraph(3, {2}, {{0, 1, 1.0}, {0, 2, 1.0}}), Error); // two constant shapes
  EXPECT_THROW(ShapeGraph(2, {1}, {{0, 1, 0.0}}), Error);              // zero weight
  EXPECT_THROW(ShapeGraph(3, {1, 2}, {{0, 1, 1.0}}), Error);           // a free shape in no segment
  EXPECT_THROW(ShapeGraph(2, {1}, {{0, 5, 1.0}}), Error);              // out of range
}

// Shapes 0, 1 constant; 2, 3 the inner shapes of chains from 0 and 1; 4 the shared end.
// Blocks: 2, 3, 4; block 2 (shape 4) has both others as lower neighbours.
ShapeGraph TwoChains() {
  return ShapeGraph(5, {2, 3, 4}, {{0, 2, 1.5}, {2, 4, 1.5}, {1, 3, 0.5}, {3, 4, 0.5}});
}

TEST(ShapeGraph, AdjacencyOfTwoChains) {
  const ShapeGraph g = TwoChains();
  EXPECT_EQ(g.lower_neighbours(2), (std::vector<int>{0, 1}));
  EXPECT_TRUE(g.lower_neighbours(1).empty());
}

struct GraphShapes {
  Topology topology;
  std::vector<Positions> shapes;
};

GraphShapes MakeShapes() {
  const TriangleMesh plate = MakePlate(5, 5);
  GraphShapes s{Topology::FromFaces(plate.faces, plate.vertices.rows()), {}};
  std::mt19937 rng(5);
  const Positions a = RollPlate(plate.vertices, 0.4), b = BendPlate(plate.vertices, 0.3, -0.2);
  const Positions mean = AddBump(plate.vertices, 0.1, 0.3);
  s.shapes = {a, b, testing::Perturb(Blend(a, mean, 0.5), 1e-2, &rng), testing::Perturb(Blend(b, mean, 0.5), 1e-2, &rng),
              mean};
  return s;
}

TEST(ShapeGraphProblem, EnergyGradientAndHessianOfTwoChains) {
  const GraphShapes s = MakeShapes();
  const Material material{1.0, 2.0, 1e-2};
  const ShapeGraph graph = TwoChains();
  std::vector<VertexDofs> dofs;
  // No gauge: every coordinate is an unknown, so finite differences move one vertex.
  for (int b = 0; b < graph.num_blocks(); ++b)
    dofs.push_back(ChooseVertexDofs(s.topology, s.shapes[graph.shape(b)], {}, false));
  internal::PathNewtonProblem problem(s.topology, material, graph, dofs, {}, HessianSource::kHandDerived, 2);
  ASSERT_EQ(problem.num_unknowns(), 3 * 3 * s.topology.num_vertices);
  problem.SetDroppedEnergy(s.shapes);
  double expected = 0.0;
  for (const ShapeSegment& e : graph.segments())
    expected += e.weight * ElasticEnergy(s.topology, s.shapes[e.undeformed], s.shapes[e.deformed], material).total;
  EXPECT_NEAR(problem.Energy(s.shapes), expected, 1e-13 * expected);

  Eigen::VectorXd gradient;
  Eigen::SparseMatrix<double> hessian;
  double el = 0.0;
  EXPECT_NEAR(problem.Evaluate(s.shapes, &gradient, &el, &hessian), expected, 1e-13 * expected);
  EXPECT_DOUBLE_EQ(el, gradient.cwiseAbs().maxCoeff());
  const Eigen::SparseMatrix<double> full = hessian.selfadjointView<Eigen::Upper>();
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> uniform(-1.0, 1.0);
  Eigen::VectorXd direction(problem.num_unknowns());
  for (Eigen::Index i = 0; i < direction.size(); ++i) direction[i] = uniform(rng);
  const double h = 1e-6;
  std::vector<Positions> plus = s.shapes, minus = s.shapes;
  problem.Step(direction, h, &plus);
  problem.Step(direction, -h, &minus);
  // Directional derivative of E and of the gradient (central differences).
  const double slope = (problem.Energy(plus) - problem.Energy(minus)) / (2 * h);
  EXPECT_NEAR(gradient.dot(direction), slope, 1e-6 * std::abs(slope));
  Eigen::VectorXd g_plus, g_minus;
  problem.Evaluate(plus, &g_plus, &el, nullptr);
  problem.Evaluate(minus, &g_minus, &el, nullptr);
  const Eigen::VectorXd fd = (g_plus - g_minus) / (2 * h);
  const Eigen::VectorXd product = full * direction;
  EXPECT_LE((product - fd).cwiseAbs().maxCoeff(), 1e-6 * product.cwiseAbs().maxCoeff());
  // The two chains do not couple except through the shared shape.
  const int m3 = 3 * s.topology.num_vertices;
  EXPECT_EQ(Eigen::MatrixXd(full.block(0, m3, m3, m3)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(Eigen::MatrixXd(full.block(0, 2 * m3, m3, m3)).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(Eigen::MatrixXd(full.block(m3, 2 * m3, m3, m3)).cwiseAbs().maxCoeff(), 0.0);
}

}  // namespace
}  // namespace shellspace
