// The maps between coordinates and reduced unknowns (src/model/vertex_dofs.h): Prolong
// and Restrict are adjoint (z . P^T g = (P z) . g), fixed vertices do not move, and
// the magnitudes are each vertex's largest absolute coordinate.
#include "model/vertex_dofs.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "shellspace/gauge.h"
#include "shellspace/procedural.h"
#include "shellspace/topology.h"

namespace shellspace {
namespace {

TEST(VertexDofs, ProlongAndRestrictAreAdjointAndFixedVerticesStay) {
  const TriangleMesh plate = MakePlate(6, 4);
  const Topology topology = Topology::FromFaces(plate.faces, plate.vertices.rows());
  const int m = topology.num_vertices;
  std::vector<bool> fixed(m, false);
  fixed[0] = fixed[5] = true;
  const Positions shape = RollPlate(plate.vertices, 0.4);
  const VertexDofs dofs = ChooseVertexDofs(topology, shape, fixed);
  ASSERT_LT(dofs.num_dofs, 3 * m - 6);  // fixed vertices and the gauge removed
  Eigen::VectorXd z(dofs.num_dofs), g(3 * m);
  for (int i = 0; i < z.size(); ++i) z[i] = std::sin(1.0 + i);
  for (int i = 0; i < g.size(); ++i) g[i] = std::cos(2.0 + 3 * i);
  Positions moved = shape;
  internal::Prolong(dofs, z.data(), 0.5, &moved);
  const Positions delta = moved - shape;
  Eigen::VectorXd restricted(dofs.num_dofs);
  internal::Restrict(dofs, g.data(), restricted.data());
  const double lhs = 0.5 * z.dot(restricted);
  const double rhs = Eigen::Map<const Eigen::VectorXd>(delta.data(), 3 * m).dot(g);
  EXPECT_NEAR(lhs, rhs, 1e-12 * std::abs(rhs) + 1e-14);
  for (int v = 0; v < m; ++v)
    if (dofs.dims[v] == 0) EXPECT_EQ(delta.row(v).cwiseAbs().maxCoeff(), 0.0) << "vertex " << v;
  Eigen::VectorXd magnitude(dofs.num_dofs);
  internal::RestrictMagnitudes(dofs, shape, magnitude.data());
  for (int v = 0; v < m; ++v)
    for (int j = 0; j < dofs.dims[v]; ++j) EXPECT_EQ(magnitude[dofs.offset[v] + j], shape.row(v).cwiseAbs().maxCoeff());
}

}  // namespace
}  // namespace shellspace
