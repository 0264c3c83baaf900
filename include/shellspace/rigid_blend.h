// shellspace/rigid_blend.h
//
// Shapes between A and B that blend each triangle's rotation and stretch instead of
// its vertices (as-rigid-as-possible shape interpolation, Alexa, Cohen-Or and Levin
// 2000): an initial path that stays free of collapsed triangles where the linear blend
// (1 - t) A + t B is not, e.g. between shapes turned far against each other.
//
// Per triangle f, the linear map F_f taking A's edges and unit normal onto B's is
// split into rotation and stretch, F_f = R_f S_f (polar decomposition, det R_f = 1).
// At t, F_f(t) = R_f(t) ((1 - t) I + t S_f), and the shape's vertices are the
// least-squares fit of its edges to F_f(t) applied to A's edges (each edge weighted by
// 1 / |edge in A|^2). The rotations R_f(t) come from the turns between neighbouring
// triangles in their own frames, R_g(t) = R_f(t) exp(t log(R_f^T R_g)) for each hinge
// (least squares over 3 x 3 matrices, each component anchored at its least rotated
// triangle s by exp(t log R_s), then the nearest rotations; linear rotation-invariant
// coordinates, Lipman et al. 2005). The turns add up along the mesh, so turns beyond
// pi (a cylinder twisted by 2 pi: pi halfway) are carried as turns.
// Fixed vertices (mask, may be empty) are placed on the linear blend of A and B and
// the rest fitted around them; without any, each component's centroid moves linearly
// from A's to B's. At t = 0 and t = 1 the result is A and B (to rounding).
//
// Units: those of A and B. Cost: one sparse Cholesky factorization of the mesh's edge
// Laplacian for all t and a few solves of 3 columns per shape; per shape one sparse
// Cholesky of the rotations' system (3 unknowns per face, the faces' adjacency).
#ifndef SHELLSPACE_RIGID_BLEND_H_
#define SHELLSPACE_RIGID_BLEND_H_

#include <vector>

#include "shellspace/path_energy.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// The K + 1 shapes at t = k / K, k = 0..K (the first A, the last B). Throws
// shellspace::Error if A and B do not have the topology's vertices, K < 1, or a
// triangle of A or B has no area.
Path RigidBlendPath(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                    const std::vector<bool>& fixed = {});

// The smallest ratio, over the triangles, of a triangle's area in the linear blend
// (1 - t) A + t B at t = k / K (0 < k < K) to the smaller of its areas in A and B: 1
// for rigid translations, 0 where the linear blend collapses a triangle.
double LinearBlendAreaRatio(const Topology& topology, const Positions& a, const Positions& b, int num_steps);

}  // namespace shellspace

#endif  // SHELLSPACE_RIGID_BLEND_H_
