// shellspace/fixed_vertices.h
//
// Fixed vertices and how they move: one type for every operation that takes them
// (InterpolationOptions, ExtrapolationOptions, TransportOptions). A fixed vertex has
// no equation and no unknown; the operation places it by `motion`.
#ifndef SHELLSPACE_FIXED_VERTICES_H_
#define SHELLSPACE_FIXED_VERTICES_H_

#include <string>
#include <vector>

namespace shellspace {

// Where the fixed vertices of a computed shape are.
//  - kHold: an extrapolation step leaves them at their positions in s_k (they stop
//    where the given pair left them). Interpolation and transport have no such motion
//    and reject it.
//  - kLinear: they move linearly. In a geodesic s_0 = A .. s_K = B, shape k has them at
//    their linear blend (1 - k/K) A + k/K B; an extrapolation step puts them at
//    2 s_k - s_{k-1}, continuing the motion of the given pair, so shooting from the
//    first two shapes of a masked discrete geodesic reproduces it and Schild's ladder
//    extrapolates consistently with its geodesics.
enum class FixedMotion { kHold, kLinear };

// The fixed vertices of an operation: mask[v] fixes vertex v (one entry per vertex;
// empty: no vertex fixed), `motion` places them.
struct FixedVertices {
  std::vector<bool> mask;
  FixedMotion motion = FixedMotion::kLinear;

  // Whether vertex v is fixed (false for every v with an empty mask).
  bool IsFixed(int v) const { return !mask.empty() && mask[v]; }
  // Whether any vertex is fixed.
  bool Any() const;
  // Throws shellspace::Error("<where>: ...") unless the mask is empty or has
  // `num_vertices` entries.
  void Validate(int num_vertices, const std::string& where) const;
  // Validate, and also motion kLinear and at least one free vertex: what the solvers
  // over paths (interpolation, means, splines, transport) require.
  void ValidateLinear(int num_vertices, const std::string& where) const;
};

}  // namespace shellspace

#endif  // SHELLSPACE_FIXED_VERTICES_H_
