// Internal: the part of a model that a computation with fixed vertices needs.
//
// An element (a triangle of the membrane term, a hinge of the bending term) whose
// vertices are all fixed has constant energy and no derivative with respect to any
// unknown: it is left out of the model (no residual block, no Hessian scatter, no
// gradient evaluation). A fixed vertex that no kept element reads is not modelled at
// all (no parameter block, no row in any pattern); so a region of the mesh cut off by
// a fixed band, or lying entirely inside a fixed region, costs nothing. A term that is
// switched off or has weight 0 contributes no element.
//
// The kept model has exactly the free unknowns, gradient and Hessian of the full one
// (the dropped elements contribute only to fixed vertices), and its energy differs
// by the constant energy of the dropped elements, which DroppedPathEnergy gives.
// Used by the path-energy Ceres problem, the path Newton solver and the
// Euler-Lagrange residual; extrapolation can use it the same way (one step is a path
// with K = 2 whose middle shape is solved for).
#ifndef SHELLSPACE_SRC_MODEL_REDUCTION_H_
#define SHELLSPACE_SRC_MODEL_REDUCTION_H_

#include <vector>

#include "shellspace/gauge.h"
#include "shellspace/material.h"
#include "shellspace/path_energy.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"
#include "model/shape_graph.h"

namespace shellspace {
namespace internal {

struct ActiveModel {
  // Kept elements in increasing index order: faces (membrane) and indices into
  // topology.hinges (bending); dropped_* the complement within the terms in use.
  std::vector<int> faces, hinges;
  std::vector<int> dropped_faces, dropped_hinges;
  // referenced[v]: a kept element reads vertex v (free vertices always are, unless no
  // element of a term in use contains them).
  std::vector<bool> referenced;
  int num_free_vertices = 0;
  int num_referenced_vertices = 0;
};

// `fixed`: mask (empty: none). `membrane`, `bending`: the terms in use (pass
// bending = false where eta = 0). With `reduce` false every element of the terms in
// use is kept (the full model). Throws shellspace::Error if the mask has the wrong size.
ActiveModel FindActiveModel(const Topology& topology, const std::vector<bool>& fixed, bool membrane, bool bending,
                            bool reduce = true);

// The size of a model over `num_segments` energies W with the given active set and
// free-shape DOFs (one VertexDofs per free shape), and of the full model (every vertex
// of every free shape, every element of every segment, for the terms in use).
ModelSize GraphModelSize(const ActiveModel& model, int num_segments, const std::vector<VertexDofs>& dofs);
ModelSize FullGraphModelSize(const Topology& topology, int num_free_shapes, int num_segments, bool membrane,
                             bool bending);
// The same for a K-step path (K segments, K - 1 free shapes; empty for K < 2).
ModelSize PathModelSize(const ActiveModel& model, int num_steps, const std::vector<VertexDofs>& dofs);
ModelSize FullPathModelSize(const Topology& topology, int num_steps, bool membrane, bool bending);

// sum_e w_e W[s_{u_e}, s_{d_e}] over the graph's segments (shape_graph.h), restricted
// to the dropped elements (hand-derived values): the constant by which the full
// model's E exceeds the kept model's. `shapes`: all the graph's shapes.
double DroppedEnergy(const Topology& topology, const Path& shapes, const ShapeGraph& graph, const Material& material,
                     const ActiveModel& model);

// dW/ds and dW/ds~ (3m each, vertex-major) of W[x, y] summed over the given
// elements only (hand-derived), faces first, then hinges, in the given order.
void AddElementGradients(const Topology& topology, const Positions& x, const Positions& y, const Material& material,
                         const std::vector<int>& faces, const std::vector<int>& hinges, Eigen::VectorXd* grad_x,
                         Eigen::VectorXd* grad_y);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_MODEL_REDUCTION_H_
