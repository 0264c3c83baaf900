// Internal: multiresolution interpolation over a given mesh hierarchy
// (InterpolationOptions::levels, docs/solvers.md): the geodesic of the hierarchy's
// first two shapes solved on the coarsest level, prolonged (multires/prolongation.h)
// and solved again on each finer level, up to levels[0], whose solve has
// `options`' own tolerances and so the single-level stopping rule.
#ifndef SHELLSPACE_SRC_MULTIRES_MULTIRES_INTERPOLATION_H_
#define SHELLSPACE_SRC_MULTIRES_MULTIRES_INTERPOLATION_H_

#include "multires/prolongation.h"
#include "shellspace/interpolation.h"
#include "shellspace/mesh_hierarchy.h"

namespace shellspace {
namespace internal {

// `hierarchy.levels[l].shapes` hold A and B first (further shapes are ignored);
// `options.levels` and `options.fixed` are ignored (each level has its fixed
// vertices), `options.initial_guess` must be empty. Fills report->levels. Each coarse
// level is freed once prolonged from, so that the finer solves run beside as little of
// the hierarchy as possible (pass it moved to save the copy).
Path InterpolateOnHierarchy(MeshHierarchy hierarchy, int num_steps, const Material& material,
                            const InterpolationOptions& options, InterpolationReport* report,
                            DetailTransfer transfer = DetailTransfer::kLocalFrames);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_MULTIRES_MULTIRES_INTERPOLATION_H_
