// shellspace/material.h
//
// Material parameters of the thin-shell energy
//     W[s, s~] = W_mem[s, s~] + eta * W_bend[s, s~]
// (conventions: docs/energies.md). mu and lambda are the Lame-type
// parameters of the membrane density Wd; eta is the bending weight relative to the
// membrane. The paper's thickness form delta * W_mem + delta^3 * W_bend, divided by
// delta, is this form with eta = delta^2.
//
// Units: the membrane energy scales with area (length^2), the bending energy is
// scale-invariant, so eta has units of length^2. Scaling a scene by c keeps the
// ratio of the two terms when eta is scaled by c^2.
#ifndef SHELLSPACE_MATERIAL_H_
#define SHELLSPACE_MATERIAL_H_

#include <cmath>
#include <string>

#include "shellspace/types.h"

namespace shellspace {

struct Material {
  double mu = 1.0;                // membrane shear weight (> 0)
  double lambda = 1.0;            // membrane area weight (> 0)
  double bending_weight = 1e-3;   // eta (>= 0); thickness delta = sqrt(eta)

  static Material FromThickness(double delta, double mu = 1.0, double lambda = 1.0) {
    return Material{mu, lambda, delta * delta};
  }
  double thickness() const { return std::sqrt(bending_weight); }

  // Throws shellspace::Error naming the offending parameter unless mu > 0,
  // lambda > 0 and eta >= 0, all finite.
  void Validate() const {
    auto finite = [](double x) { return std::isfinite(x); };
    if (!finite(mu) || mu <= 0) throw Error("material: mu must be finite and > 0, got " + std::to_string(mu));
    if (!finite(lambda) || lambda <= 0)
      throw Error("material: lambda must be finite and > 0, got " + std::to_string(lambda));
    if (!finite(bending_weight) || bending_weight < 0)
      throw Error("material: bending weight must be finite and >= 0, got " + std::to_string(bending_weight));
  }
};

}  // namespace shellspace

#endif  // SHELLSPACE_MATERIAL_H_
