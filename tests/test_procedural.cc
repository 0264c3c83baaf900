// The procedural deformations of src/core/procedural.cc against closed forms.
#include <cmath>

#include <gtest/gtest.h>

#include "shellspace/procedural.h"

namespace shellspace {
namespace {

TEST(TwistPlate, TurnsEachCrossSectionAboutTheMidlineIntoAHelicoid) {
  const int n = 8;
  const TriangleMesh plate = MakePlate(n, n, 2.0, 1.0);  // x in [0, 2], y in [0, 1]
  const double angle = 1.3;
  const Positions twisted = TwistPlate(plate.vertices, angle);
  for (int v = 0; v < plate.vertices.rows(); ++v) {
    const double x = plate.vertices(v, 0), y = plate.vertices(v, 1) - 0.5;
    const double phi = angle * (x / 2.0 - 0.5);  // the ends turn by -angle / 2 and +angle / 2
    EXPECT_NEAR(twisted(v, 0), x, 1e-15);
    EXPECT_NEAR(twisted(v, 1), 0.5 + y * std::cos(phi), 1e-15);
    EXPECT_NEAR(twisted(v, 2), y * std::sin(phi), 1e-15);
  }
  // A fibre at distance r from the axis is a helix: the chord between neighbouring grid
  // vertices, a step h apart in x, is sqrt(h^2 + (2 r sin(angle h / (2 width)))^2).
  const double h = 2.0 / n, r = 0.5;
  const double chord = std::sqrt(h * h + std::pow(2 * r * std::sin(angle * h / 4.0), 2));
  for (int i = 0; i < n; ++i) {  // along the edge y = 0: vertices i and i + 1 of row 0
    EXPECT_NEAR((twisted.row(i + 1) - twisted.row(i)).norm(), chord, 1e-14);
  }
  EXPECT_THROW(TwistPlate(Positions::Zero(3, 3), 1.0), Error);
}

}  // namespace
}  // namespace shellspace
