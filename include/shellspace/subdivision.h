// shellspace/subdivision.h
//
// 1-to-4 midpoint subdivision of a triangle mesh, applied identically to several
// shapes in correspondence (one topology), for mesh-resolution studies.
//
// Each level splits every triangle (a, b, c) into (a, m_ab, m_ca), (m_ab, b, m_bc),
// (m_ca, m_bc, c) and (m_ab, m_bc, m_ca), orientation kept. The coarse vertices keep
// their indices 0 .. n - 1 and positions; the new vertex of edge e (Topology::edges
// order) gets index n + e and, in every shape, the midpoint of that edge's endpoints.
// So coarse and fine shapes can be compared on the coarse vertices (a fine solution
// restricted to rows 0 .. n - 1). The subdivided surface is the same piecewise-flat
// surface: to approximate a smooth deformation at every level, apply it to the
// subdivided undeformed shape instead (procedural.h's BendPlate etc.). V - E + F and
// the boundary loops' count are preserved; V grows to V + E, F to 4 F.
#ifndef SHELLSPACE_SUBDIVISION_H_
#define SHELLSPACE_SUBDIVISION_H_

#include <vector>

#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

struct SubdividedShapes {
  Topology topology;
  std::vector<Positions> shapes;  // in the order given
};

// `levels` >= 0 rounds of 1-to-4 midpoint subdivision of `topology` and of each of
// `shapes` (each num_vertices x 3). Throws shellspace::Error for a negative level or
// a shape of the wrong size.
SubdividedShapes SubdivideMidpoint(const Topology& topology, const std::vector<Positions>& shapes, int levels = 1);

}  // namespace shellspace

#endif  // SHELLSPACE_SUBDIVISION_H_
