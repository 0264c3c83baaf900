// Internal: the InterpolationOptions of the geodesics an operation over many shapes
// solves (the means' initial paths, the spline's initialization and kinked midpoints),
// from that operation's own options: the fields every such options struct shares (and
// the other way, the MeanOptions of interpolation's elastic averages); and the time
// budget that the solves of one interpolation share.
#ifndef SHELLSPACE_SRC_CALCULUS_GEODESIC_OPTIONS_H_
#define SHELLSPACE_SRC_CALCULUS_GEODESIC_OPTIONS_H_

#include <algorithm>
#include <limits>

#include "shellspace/interpolation.h"
#include "core/parallel.h"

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

// What is left of `options.time_limit_seconds` since `start`, for a solve that comes
// later in the same call (0 stays 0: no limit). A spent budget leaves the smallest
// positive one, so that the later solve stops before its first step.
inline double TimeLeft(const InterpolationOptions& options, Clock::time_point start) {
  if (options.time_limit_seconds <= 0.0) return 0.0;
  return std::max(options.time_limit_seconds - SecondsSince(start), std::numeric_limits<double>::min());
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CALCULUS_GEODESIC_OPTIONS_H_
