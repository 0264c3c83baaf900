// shellspace/path_statistics.h
//
// How far the intrinsic geometry along a path is from the linear blend of its ends'
// (the statistic of the paper's Fig. 4, after Winkler et al. 2010): for every inner
// shape s_k of a path s_0 .. s_K (t = k / K),
//   edge lengths:     |l_k(e) - l_lin(e)| / l_lin(e),  l_lin = (1 - t) l_0(e) + t l_K(e),
//                     relative, over every edge of the mesh;
//   dihedral angles:  |theta_k(e) - theta_lin(e)|,    theta_lin = (1 - t) theta_0 + t theta_K,
//                     in radians, over every interior edge (the signed angle of
//                     bending_cost.h, so a flat hinge has angle 0).
// Each edge's deviation is its largest over the inner shapes. Reported: the largest
// over all edges, and the largest after omitting the worst `omit_fraction` of the edges
// (the paper omits the worst 1 %). Cost: O(K edges + edges log edges).
#ifndef SHELLSPACE_PATH_STATISTICS_H_
#define SHELLSPACE_PATH_STATISTICS_H_

#include "shellspace/path_energy.h"
#include "shellspace/topology.h"

namespace shellspace {

struct LinearDeviation {
  double max_length = 0.0;             // relative (0.72 = 72 %)
  double max_length_without_worst = 0.0;
  double max_angle = 0.0;              // radians
  double max_angle_without_worst = 0.0;
  double omit_fraction = 0.0;
  int edges = 0;    // edges measured for lengths
  int hinges = 0;   // interior edges measured for angles
  int inner_shapes = 0;
};

// Throws shellspace::Error for a path of fewer than 3 shapes, shapes whose vertex
// count differs from the topology's, an edge of zero length in s_0 or s_K, and
// omit_fraction outside [0, 1).
LinearDeviation PathLinearDeviation(const Topology& topology, const Path& path, double omit_fraction = 0.01);

}  // namespace shellspace

#endif  // SHELLSPACE_PATH_STATISTICS_H_
