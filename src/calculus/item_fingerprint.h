// Internal: the pieces of an ItemFingerprint (shellspace/item_source.h) that the
// collection computations share: the bytes of shapes and of the geodesic solves'
// settings that change their results.
#ifndef SHELLSPACE_SRC_CALCULUS_ITEM_FINGERPRINT_H_
#define SHELLSPACE_SRC_CALCULUS_ITEM_FINGERPRINT_H_

#include <vector>

#include "core/bytes.h"
#include "shellspace/interpolation.h"
#include "shellspace/material.h"
#include "shellspace/types.h"

namespace shellspace {
namespace internal {

inline void PutShapes(const std::vector<Positions>& shapes, ByteWriter* out) {
  out->Put<uint64_t>(shapes.size());
  for (const Positions& shape : shapes) out->PutMatrix(shape);
}

inline void PutMaterial(const Material& material, ByteWriter* out) {
  out->Put(material.mu).Put(material.lambda).Put(material.bending_weight);
}

// Every field of a geodesic solve's options that its result depends on (the initial
// guess and fixed mask belong to the inputs; progress to neither).
inline void PutGeodesicSettings(const InterpolationOptions& o, ByteWriter* out) {
  out->Put(o.solver).Put(o.hessian).Put(o.linear_solver).Put(o.ordering).Put(o.initial_path);
  out->Put(o.ceres_strategy).Put(o.ceres_linear_solver).Put(o.coarse_to_fine).Put(o.continuation_levels);
  out->Put(o.continuation_factor).Put(o.fixed.motion).Put(o.reduce_model).Put(o.relative_tolerance);
  out->Put(o.absolute_tolerance).Put(o.continue_to_rounding_floor).Put(o.max_iterations).Put(o.num_threads);
}

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CALCULUS_ITEM_FINGERPRINT_H_
