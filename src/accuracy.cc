#include "shellspace/accuracy.h"

#include "shellspace/types.h"

namespace shellspace {

Accuracy ParseAccuracy(const std::string& name) {
  if (name == "preview") return Accuracy::kPreview;
  if (name == "default") return Accuracy::kDefault;
  if (name == "reference") return Accuracy::kReference;
  throw Error("accuracy: expected preview, default or reference, got '" + name + "'");
}

std::string AccuracyName(Accuracy accuracy) {
  switch (accuracy) {
    case Accuracy::kPreview: return "preview";
    case Accuracy::kDefault: return "default";
    case Accuracy::kReference: return "reference";
  }
  return "default";
}

namespace {

// Interpolation presets relative to a given set of defaults (InterpolationOptions' or
// TransportOptions' geodesics).
void ApplyInterpolation(Accuracy accuracy, const InterpolationOptions& defaults, InterpolationOptions* options) {
  options->relative_tolerance = defaults.relative_tolerance;
  options->absolute_tolerance = defaults.absolute_tolerance;
  options->max_iterations = defaults.max_iterations;
  if (accuracy == Accuracy::kPreview) {
    options->relative_tolerance = 1e-4;
  } else if (accuracy == Accuracy::kReference) {
    // Newton stops at its rounding floor (path_newton.cc).
    options->relative_tolerance = 0.0;
    options->absolute_tolerance = 0.0;
    options->max_iterations = 2 * defaults.max_iterations;
  }
}

}  // namespace

void ApplyAccuracy(Accuracy accuracy, InterpolationOptions* options) {
  ApplyInterpolation(accuracy, InterpolationOptions(), options);
}

void ApplyAccuracy(Accuracy accuracy, ExtrapolationOptions* options) {
  const ExtrapolationOptions defaults;
  options->relative_tolerance = defaults.relative_tolerance;
  options->absolute_tolerance = defaults.absolute_tolerance;
  options->max_iterations = defaults.max_iterations;
  options->max_quasi_newton_iterations = defaults.max_quasi_newton_iterations;
  if (accuracy == Accuracy::kPreview) {
    options->relative_tolerance = 1e-6;
  } else if (accuracy == Accuracy::kReference) {
    // The rounding floor (extrapolation.h) decides.
    options->relative_tolerance = 0.0;
    options->absolute_tolerance = 0.0;
    options->max_iterations = 2 * defaults.max_iterations;
  }
}

void ApplyAccuracy(Accuracy accuracy, EigenmodeOptions* options) {
  const EigenmodeOptions defaults;
  options->tolerance = accuracy == Accuracy::kPreview     ? 1e-6
                       : accuracy == Accuracy::kReference ? 1e-14
                                                          : defaults.tolerance;
  options->max_iterations = accuracy == Accuracy::kReference ? 2 * defaults.max_iterations : defaults.max_iterations;
}

void ApplyAccuracy(Accuracy accuracy, TransportOptions* options) {
  ApplyInterpolation(accuracy, TransportOptions().interpolation, &options->interpolation);
  ApplyAccuracy(accuracy, &options->extrapolation);
}

}  // namespace shellspace
