// Internal: the energy of one membrane triangle and of one hinge, in double precision
// with the functors' residual code (membrane_cost.h, bending_cost.h), scaled so that
// 1/2 |r|^2 is the element's energy. Shared by ElasticEnergy (the sum) and
// FaceDissipation (the split over faces).
#ifndef SHELLSPACE_SRC_ELEMENT_ENERGY_H_
#define SHELLSPACE_SRC_ELEMENT_ENERGY_H_

#include "shellspace/bending_cost.h"
#include "shellspace/material.h"
#include "shellspace/membrane_cost.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {
namespace internal {

// Face f's membrane term A_f Wd and its undeformed area; false (energy unset) where
// the deformed triangle is degenerate.
inline bool FaceMembraneEnergy(const Topology& topology, int f, const Positions& undeformed,
                               const Positions& deformed, const Material& material, double* energy,
                               double* area = nullptr) {
  const int a = topology.faces(f, 0), b = topology.faces(f, 1), c = topology.faces(f, 2);
  auto x = [&](int v) { return undeformed.data() + 3 * v; };
  auto y = [&](int v) { return deformed.data() + 3 * v; };
  const MembraneRest<double> rest = ComputeMembraneRest(x(a), x(b), x(c));
  if (area) *area = rest.area;
  double r[4];
  if (!MembraneResiduals(rest, y(a), y(b), y(c), material.mu, material.lambda, 1.0, r)) return false;
  *energy = 0.5 * (r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  return true;
}

// The hinge's weighted bending term eta (|e| / h_e) (theta - theta~)^2; the return
// value is false where an angle is not finite (the energy is then what the residual
// gave).
inline bool HingeBendingEnergy(const Hinge& h, const Positions& undeformed, const Positions& deformed,
                               const Material& material, double* energy) {
  auto x = [&](int v) { return undeformed.data() + 3 * v; };
  auto y = [&](int v) { return deformed.data() + 3 * v; };
  double r = 0.0;
  const bool finite = HingeBendingResidual(DihedralAngle(x(h.i), x(h.j), x(h.k), x(h.l)),
                                           HingeStiffness(x(h.i), x(h.j), x(h.k), x(h.l)), y(h.i), y(h.j),
                                           y(h.k), y(h.l), material.bending_weight, &r);
  *energy = 0.5 * r * r;
  return finite;
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_ELEMENT_ENERGY_H_
