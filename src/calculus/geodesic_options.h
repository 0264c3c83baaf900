// Internal: the InterpolationOptions of the geodesics an operation over many shapes
// solves (the means' initial paths, the spline's initialization and kinked midpoints),
// from that operation's own options: the fields every such options struct shares (and
// the other way, the MeanOptions of interpolation's elastic averages).
#ifndef SHELLSPACE_SRC_CALCULUS_GEODESIC_OPTIONS_H_
#define SHELLSPACE_SRC_CALCULUS_GEODESIC_OPTIONS_H_

#include "shellspace/interpolation.h"

namespace shellspace {
namespace internal {

// Copies fixed, hessian, ordering, reduce_model and num_threads, the fields every
// such options struct shares, from `from` to `to`.
template <typename From, typename To>
void CopySharedOptions(const From& from, To* to) {
  to->fixed = from.fixed;
  to->hessian = from.hessian;
  to->ordering = from.ordering;
  to->reduce_model = from.reduce_model;
  to->num_threads = from.num_threads;
}

// The shared fields of `options`; the rest (the tolerances among them)
// InterpolationOptions' defaults.
template <typename Options>
InterpolationOptions GeodesicOptionsOf(const Options& options) {
  InterpolationOptions geodesic;
  CopySharedOptions(options, &geodesic);
  return geodesic;
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CALCULUS_GEODESIC_OPTIONS_H_
