// shellspace/dissipation.h
//
// Where a step of a path dissipates: the elastic energy W[s, s~] of deforming s
// (the undeformed, previous shape) into s~ (the deformed, next shape) split over the
// mesh, for colour-coding shapes as in the paper's Figures 3, 4 and 8.
//
// Per FACE t (the natural carrier: the membrane term is a sum over triangles):
//   membrane_t = A_t Wd(G_t), that triangle's membrane term;
//   bending_t  = eta * 1/2 sum over the interior edges e of t of the hinge term
//                (|e| / h_e)(theta_e - theta~_e)^2: each hinge's term is split half
//                to each of its two faces (boundary edges carry no hinge term);
//   total_t    = membrane_t + bending_t;
//   area_t     = A_t, the face's area in the undeformed shape s.
// Units: membrane, bending and total are energies, in the units of W (membrane
// scales with length^2, see material.h); divide by area_t for a density (energy per
// undeformed area). Conventions: docs/energies.md. Cost: O(faces + hinges).
//
// The sums over faces of membrane and bending equal ElasticEnergy(...).membrane and
// .bending (shellspace/elastic_energy.h) up to rounding: both are evaluated with the
// same residual code of membrane_cost.h and bending_cost.h. A degenerate deformed
// triangle gives +infinity in its own face (and in the faces of a hinge whose
// angle is not finite), as ElasticEnergy does for the whole.
#ifndef SHELLSPACE_DISSIPATION_H_
#define SHELLSPACE_DISSIPATION_H_

#include <Eigen/Core>

#include "shellspace/elastic_energy.h"
#include "shellspace/material.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

namespace shellspace {

// Per-element quantities of one step; every vector has one entry per face (or per
// vertex for VertexDissipation), in topology order.
struct LocalDissipation {
  Eigen::VectorXd area;      // undeformed area (of the face, or a vertex's share)
  Eigen::VectorXd membrane;  // W_mem part, energy
  Eigen::VectorXd bending;   // eta * W_bend part, energy
  Eigen::VectorXd total;     // membrane + bending

  // Sums over the elements: the step's EnergySplit.
  EnergySplit Sum() const;
  // total / area per element (energy per undeformed area).
  Eigen::VectorXd Density() const;
};

// Per-face split of W[undeformed, deformed] as described above. Throws
// shellspace::Error on shapes whose vertex count differs from the topology's and on
// an invalid material (Material::Validate).
LocalDissipation FaceDissipation(const Topology& topology, const Positions& undeformed,
                                 const Positions& deformed, const Material& material);

// The per-face split moved to the vertices: each face gives a third of its area
// and of each energy to each of its vertices. Sums are kept (Sum() is the same),
// and a vertex's Density() is the area-weighted average of the densities of its
// faces.
LocalDissipation VertexDissipation(const Topology& topology, const LocalDissipation& per_face);

}  // namespace shellspace

#endif  // SHELLSPACE_DISSIPATION_H_
