// Internal: the InterpolationOptions of the geodesics an operation over many shapes
// solves (the means' initial paths, the spline's initialization and kinked midpoints),
// from that operation's own options: the fields every such options struct shares.
#ifndef SHELLSPACE_SRC_CALCULUS_GEODESIC_OPTIONS_H_
#define SHELLSPACE_SRC_CALCULUS_GEODESIC_OPTIONS_H_

#include "shellspace/interpolation.h"

namespace shellspace {
namespace internal {

// fixed, hessian, ordering, reduce_model and num_threads of `options`; the rest (the
// tolerances among them) InterpolationOptions' defaults.
template <typename Options>
InterpolationOptions GeodesicOptionsOf(const Options& options) {
  InterpolationOptions geodesic;
  geodesic.fixed = options.fixed;
  geodesic.hessian = options.hessian;
  geodesic.ordering = options.ordering;
  geodesic.reduce_model = options.reduce_model;
  geodesic.num_threads = options.num_threads;
  return geodesic;
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CALCULUS_GEODESIC_OPTIONS_H_
