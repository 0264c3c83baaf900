// Internal: prolongation of shapes from a coarse level of a mesh hierarchy
// (mesh_hierarchy.h) to the next finer level, for multiresolution solves.
//
// The base of a coarse shape c is its linear extension P c to the fine vertices: a
// surviving vertex keeps its coarse position; a removed vertex of a level made by
// midpoint subdivision gets the midpoint of the two surviving vertices it neighbours
// (its edge's endpoints), and one of a decimated level the harmonic extension, the
// solution of L x = 0 at the removed vertices with the surviving ones as Dirichlet
// data (L the cotangent Laplacian of a reference fine shape, its weights clamped to a
// positive floor so that the system is positive definite; one CHOLMOD factorization).
//
// The detail of a fine shape f is d = f - P(restriction of f), zero at the surviving
// vertices. Prolong adds to the base of a coarse shape a detail blended from the fine
// end shapes' details, each expressed in the local frames (vertex normal, a tangent
// towards a fixed neighbour) of its own base and placed in the frames of the new
// base, so that the detail turns with the surface (deformation transfer). Prolonging
// the restriction of an end shape with its own detail reproduces it to rounding; on a
// level made by midpoint subdivision, shapes that are themselves subdivided have no
// detail, and prolongation is the subdivision.
//
// Cost: building the operator is linear in the fine mesh for subdivision levels and
// one sparse Cholesky of the removed vertices' Laplacian for decimated ones; Extend is
// a sparse product or three triangular solve pairs, Detail and Prolong linear.
#ifndef SHELLSPACE_SRC_MULTIRES_PROLONGATION_H_
#define SHELLSPACE_SRC_MULTIRES_PROLONGATION_H_

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/SparseCore>

#include "shellspace/mesh_hierarchy.h"
#include "shellspace/path_energy.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {
namespace internal {

class SupernodalCholesky;

// A coarse level's solution only seeds the next finer solve, which corrects the
// prolonged start anyway: a tighter coarse solve costs more than it saves there
// (multiresolution interpolation and extrapolation).
constexpr double kCoarseLevelRelativeTolerance = 1e-6;

// What Prolong adds to the base: nothing, the end shapes' details blended in global
// coordinates, or blended in the local frames of the bases (the default).
enum class DetailTransfer { kNone, kGlobal, kLocalFrames };

class Prolongation {
 public:
  // `fine`: the finer level's topology; `coarse`: the coarser level (its fine_vertex
  // maps into `fine`); `reference`: a fine shape whose geometry gives the harmonic
  // extension's weights (unused for a subdivision level). Throws Error where a
  // subdivision level's removed vertex does not neighbour exactly two survivors.
  Prolongation(const Topology& fine, const MeshLevel& coarse, const Positions& reference);
  ~Prolongation();
  Prolongation(const Prolongation&) = delete;
  Prolongation& operator=(const Prolongation&) = delete;

  // The restriction of a fine shape to the coarse vertices.
  Positions Restrict(const Positions& fine) const;
  // The base P c of a coarse shape (coarse.topology.num_vertices x 3).
  Positions Extend(const Positions& coarse) const;
  // The detail of fine shape `fine` in the local frames of its base (3 numbers per
  // fine vertex: along the two tangents and the normal; zero rows at survivors), or in
  // global coordinates for kGlobal.
  Positions Detail(const Positions& fine, DetailTransfer transfer) const;
  // The base of `coarse` plus `detail` (from Detail with the same transfer).
  Positions Prolong(const Positions& coarse, const Positions& detail, DetailTransfer transfer) const;

 private:
  // Columns: tangent 1, tangent 2, normal of shape x at fine vertex v.
  Eigen::Matrix3d Frame(const Positions& x, int v) const;

  const Topology& fine_;
  int num_coarse_ = 0;
  std::vector<int> fine_vertex_;  // coarse -> fine
  std::vector<int> removed_;      // fine vertices not on the coarse level
  // Subdivision levels: the two surviving neighbours (fine indices) of each removed one.
  std::vector<std::array<int, 2>> parents_;
  // Decimated levels: the harmonic extension x_r = -L_rr^{-1} L_rs x_s.
  Eigen::SparseMatrix<double> l_rr_upper_, l_rs_;
  std::unique_ptr<SupernodalCholesky> cholesky_;
  // Per fine vertex: the faces around it and the neighbour its tangent points to.
  std::vector<std::vector<int>> vertex_faces_;
  std::vector<int> tangent_neighbour_;
};

// The coarse path's shapes prolonged to the fine level: s_k = Prolong(c_k) with the
// detail (1 - k/K) d_A + k/K d_B of the fine end shapes a and b (their own detail,
// so the ends are a and b to rounding).
Path ProlongPath(const Prolongation& prolongation, const Path& coarse, const Positions& a, const Positions& b,
                 DetailTransfer transfer = DetailTransfer::kLocalFrames);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_MULTIRES_PROLONGATION_H_
