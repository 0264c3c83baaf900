// Internal: Interpolate with its final Newton solve's structure kept between calls.
#ifndef SHELLSPACE_SRC_CALCULUS_INTERPOLATION_CACHE_H_
#define SHELLSPACE_SRC_CALCULUS_INTERPOLATION_CACHE_H_

#include "shellspace/interpolation.h"

namespace shellspace {
namespace internal {

class PathNewtonCache;

// shellspace::Interpolate, the K-step Newton solve (not the coarse levels, midpoints or
// continuation levels before it) taking its problem and symbolic analyses from `cache`
// (path_newton.h; null: built for this call) and leaving them there for the next call.
// The result equals Interpolate's. (`options` by value: a caller may move a large
// initial guess in instead of keeping a copy beside the solve.)
Path Interpolate(const Topology& topology, const Positions& a, const Positions& b, int num_steps,
                 const Material& material, InterpolationOptions options, InterpolationReport* report,
                 PathNewtonCache* cache);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CALCULUS_INTERPOLATION_CACHE_H_
