// shellspace/types.h
//
// Basic types shared by every part of shellspace.
//
// A shape is the vertex positions of a triangle mesh, one row per vertex, stored
// row-major so that the 3 coordinates of vertex i are contiguous: `V.data() + 3 * i`
// is the Ceres parameter block of vertex i, and `V.data()` is one contiguous array of
// 3m doubles (x0, y0, z0, x1, ...). Gradients and Hessians use this vertex-major
// ordering of the 3m unknowns throughout.
#ifndef SHELLSPACE_TYPES_H_
#define SHELLSPACE_TYPES_H_

#include <algorithm>
#include <stdexcept>
#include <string>
#include <thread>

#include <Eigen/Core>

namespace shellspace {

// Vertex positions, m x 3, row-major (vertex-major in memory).
using Positions = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
// Triangles, n x 3 zero-based vertex indices, row-major, consistently oriented.
using Faces = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;

// A triangle mesh: positions and faces.
struct TriangleMesh {
  Positions vertices;
  Faces faces;
};

// The one exception type shellspace throws for bad input and failed operations.
// Messages are one line and name the file or argument at fault where there is one.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// Thrown where an operation stops because its `cancelled` predicate (e.g.
// DistanceMatrixOptions::cancelled) asked it to; nothing it would have returned is kept.
class Cancelled : public Error {
 public:
  explicit Cancelled(const std::string& message) : Error(message) {}
};

// The solvers' default thread count (InterpolationOptions, ExtrapolationOptions): the
// hardware threads of the machine, std::thread::hardware_concurrency(), or 1 where
// that is unknown.
inline int DefaultNumThreads() { return std::max(1, static_cast<int>(std::thread::hardware_concurrency())); }

}  // namespace shellspace

#endif  // SHELLSPACE_TYPES_H_
