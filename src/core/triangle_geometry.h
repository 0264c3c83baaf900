// Internal: the area of one triangle of a shape, |(p1 - p0) x (p2 - p0)| / 2 in the
// shape's length units squared, for the tests of collapsed triangles of the initial
// paths (rigid_blend.cc) and the failure notes of interpolation. O(1).
#ifndef SHELLSPACE_SRC_CORE_TRIANGLE_GEOMETRY_H_
#define SHELLSPACE_SRC_CORE_TRIANGLE_GEOMETRY_H_

#include <Eigen/Geometry>

#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {
namespace internal {

inline double TriangleArea(const Topology& topology, const Positions& x, int f) {
  const Eigen::Vector3d p0 = x.row(topology.faces(f, 0)), p1 = x.row(topology.faces(f, 1)),
                        p2 = x.row(topology.faces(f, 2));
  return 0.5 * (p1 - p0).cross(p2 - p0).norm();
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CORE_TRIANGLE_GEOMETRY_H_
