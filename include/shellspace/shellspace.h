// shellspace/shellspace.h
//
// Every public header of shellspace in one include (headers under
// shellspace/internal/ are not part of the API and are left out).
#ifndef SHELLSPACE_SHELLSPACE_H_
#define SHELLSPACE_SHELLSPACE_H_

#include "shellspace/accuracy.h"
#include "shellspace/bending_cost.h"
#include "shellspace/dissipation.h"
#include "shellspace/distances.h"
#include "shellspace/eigenmodes.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/element_derivatives.h"
#include "shellspace/embedding.h"
#include "shellspace/extrapolation.h"
#include "shellspace/fixed_vertices.h"
#include "shellspace/gauge.h"
#include "shellspace/input_files.h"
#include "shellspace/interpolation.h"
#include "shellspace/item_source.h"
#include "shellspace/material.h"
#include "shellspace/mean.h"
#include "shellspace/membrane_cost.h"
#include "shellspace/mesh_hierarchy.h"
#include "shellspace/mesh_io.h"
#include "shellspace/metric.h"
#include "shellspace/names.h"
#include "shellspace/path_energy.h"
#include "shellspace/path_io.h"
#include "shellspace/path_statistics.h"
#include "shellspace/pga.h"
#include "shellspace/pga_model_io.h"
#include "shellspace/procedural.h"
#include "shellspace/process_group.h"
#include "shellspace/reference.h"
#include "shellspace/rigid_blend.h"
#include "shellspace/shape.h"
#include "shellspace/spline.h"
#include "shellspace/subdivision.h"
#include "shellspace/termination.h"
#include "shellspace/topology.h"
#include "shellspace/transport.h"
#include "shellspace/types.h"
#include "shellspace/vertex_selection.h"

#endif  // SHELLSPACE_SHELLSPACE_H_
