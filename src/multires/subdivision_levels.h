// multires/subdivision_levels.h
//
// The exact coarse mesh of a 1-to-4 midpoint subdivision (shellspace/subdivision.h),
// recognised from the connectivity and checked in every shape.
//
// Detection does not rely on vertex or face order. Per connected component the face
// labelling of a subdivision (corner faces with one coarse vertex, centre faces with
// none) is propagated from one seed face under each of its four hypotheses; a
// hypothesis is accepted only if the whole component is then exactly the four
// children (a, m_ab, m_ca), (m_ab, b, m_bc), (m_ca, m_bc, c), (m_ab, m_bc, m_ca) of
// coarse oriented triangles (a, b, c), each new vertex m_uv lies on one coarse edge,
// and in every shape |x_m - (x_u + x_w) / 2| <= 1e-9 |x_u - x_w| + 8 eps max(|x_u|,
// |x_w|) (max norm; exact for SubdivideMidpoint's output, also after an OBJ/PLY round
// trip at 17 digits). Where several hypotheses pass (a periodic grid), the one whose
// sorted coarse vertex list is lexicographically smallest wins, so SubdivideMidpoint's
// numbering (coarse vertices 0 .. n - 1) is recovered. A mesh that passes is a midpoint
// subdivision, whatever it looks like; anything else gives no level.
//
// The coarse vertices are renumbered in increasing fine index (fine_vertex); coarse
// faces come in the order of their lowest-indexed child, each starting at the coarse
// vertex of its lowest-indexed corner child, so SubdivideMidpoint's output gives back
// its input's faces row for row. Cost O(F) per hypothesis, with F the fine faces.
#ifndef SHELLSPACE_MULTIRES_SUBDIVISION_LEVELS_H_
#define SHELLSPACE_MULTIRES_SUBDIVISION_LEVELS_H_

#include <optional>

#include "shellspace/mesh_hierarchy.h"

namespace shellspace {

// The coarse level `fine` is the exact midpoint subdivision of (from_subdivision =
// true, shapes and fixed mask restricted to the coarse vertices), or nullopt.
std::optional<MeshLevel> CoarsenSubdivision(const MeshLevel& fine);

}  // namespace shellspace

#endif  // SHELLSPACE_MULTIRES_SUBDIVISION_LEVELS_H_
