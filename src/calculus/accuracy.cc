#include "shellspace/accuracy.h"

#include "shellspace/types.h"

namespace shellspace {

namespace {

// The stopping fields every preset sets, relative to `defaults`: preview loosens the
// relative tolerance to `preview_relative`; reference sets both tolerances to 0 (Newton
// then stops at its rounding floor, extrapolation.h) and allows twice the iterations.
template <typename Options>
void ApplyStopping(Accuracy accuracy, const Options& defaults, double preview_relative, Options* options) {
  options->relative_tolerance = defaults.relative_tolerance;
  options->absolute_tolerance = defaults.absolute_tolerance;
  options->max_iterations = defaults.max_iterations;
  if (accuracy == Accuracy::kPreview) {
    options->relative_tolerance = preview_relative;
  } else if (accuracy == Accuracy::kReference) {
    options->relative_tolerance = 0.0;
    options->absolute_tolerance = 0.0;
    options->max_iterations = 2 * defaults.max_iterations;
  }
}

// Interpolation presets relative to a given set of defaults (InterpolationOptions' or
// TransportOptions' geodesics).
// Path Newton (interpolation, the means): reference keeps the default tolerances and
// continues from them to the rounding floor, so that it never ends less accurate than
// default does, whatever rounding decides past the tolerance.
template <typename Options>
void ApplyPathStopping(Accuracy accuracy, const Options& defaults, Options* options) {
  ApplyStopping(accuracy == Accuracy::kReference ? Accuracy::kDefault : accuracy, defaults, 1e-4, options);
  options->continue_to_rounding_floor = accuracy == Accuracy::kReference;
  if (accuracy == Accuracy::kReference) options->max_iterations = 2 * defaults.max_iterations;
}

void ApplyInterpolation(Accuracy accuracy, const InterpolationOptions& defaults, InterpolationOptions* options) {
  ApplyPathStopping(accuracy, defaults, options);
}

}  // namespace

void ApplyAccuracy(Accuracy accuracy, InterpolationOptions* options) {
  ApplyInterpolation(accuracy, InterpolationOptions(), options);
}

void ApplyAccuracy(Accuracy accuracy, MeanOptions* options) { ApplyPathStopping(accuracy, MeanOptions(), options); }

void ApplyAccuracy(Accuracy accuracy, ExtrapolationOptions* options) {
  const ExtrapolationOptions defaults;
  ApplyStopping(accuracy, defaults, 1e-6, options);
  options->max_quasi_newton_iterations = defaults.max_quasi_newton_iterations;
}

void ApplyAccuracy(Accuracy accuracy, EigenmodeOptions* options) {
  const EigenmodeOptions defaults;
  options->tolerance = accuracy == Accuracy::kPreview     ? 1e-6
                       : accuracy == Accuracy::kReference ? 1e-14
                                                          : defaults.tolerance;
  options->max_iterations = accuracy == Accuracy::kReference ? 2 * defaults.max_iterations : defaults.max_iterations;
}

void ApplyAccuracy(Accuracy accuracy, SplineOptions* options) {
  const SplineOptions defaults;
  options->relative_tolerance = accuracy == Accuracy::kPreview     ? kSplinePreviewTolerance
                                : accuracy == Accuracy::kReference ? kSplineReferenceTolerance
                                                                   : defaults.relative_tolerance;
  options->absolute_tolerance = defaults.absolute_tolerance;
  options->max_iterations = accuracy == Accuracy::kReference ? 2 * defaults.max_iterations : defaults.max_iterations;
  InterpolationOptions geodesic;
  ApplyAccuracy(accuracy, &geodesic);
  options->geodesic_relative_tolerance =
      accuracy == Accuracy::kDefault ? defaults.geodesic_relative_tolerance : geodesic.relative_tolerance;
}

void ApplyAccuracy(Accuracy accuracy, TransportOptions* options) {
  ApplyInterpolation(accuracy, TransportOptions().interpolation, &options->interpolation);
  ApplyAccuracy(accuracy, &options->extrapolation);
}

}  // namespace shellspace
