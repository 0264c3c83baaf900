// shellspace/accuracy.h
//
// Named points of the speed-accuracy curve of shellspace's solvers. A preset sets the
// stopping tolerances and iteration caps of a solver's options; everything else
// (solver, linear solver, K, mesh) is left as the caller chose it. The discretization
// error (time steps K, mesh resolution) is the user's choice and is not changed by a
// preset: docs/study/study.md measures it next to the solver error.
//
//  - kPreview: loose tolerances for interactive exploration. Interpolation stops at
//    an Euler-Lagrange (EL) residual of 1e-4 of the linear blend's (the means: of the
//    gradient at their start); extrapolation at
//    1e-6 of the predictor's residual; eigenmodes at a Ritz tolerance of 1e-6.
//  - kDefault: the options structs' defaults (InterpolationOptions: EL 1e-10 relative,
//    1e-12 absolute; ExtrapolationOptions: 1e-12 relative; EigenmodeOptions 1e-10;
//    TransportOptions: as it documents).
//  - kReference: the tightest residual the solvers can certify. Interpolation and the
//    means keep the default tolerances and continue from them to Newton's rounding
//    floor (continue_to_rounding_floor, interpolation.h), returning the iterate of
//    least residual: by construction never less accurate than kDefault. Extrapolation:
//    relative and absolute tolerances 0, so its Newton runs until its rounding floor
//    (extrapolation.h). More iterations allowed. Eigenmodes: Ritz tolerance 1e-14.
//
// The default is the cheapest setting that reaches the rounding floor on the study's
// scenes (one quadratic Newton iteration separates it from preview), and preview the
// choice when errors of about 1e-6 of the bounding-box diagonal are enough; the solver
// error of both is far below the discretization error of K and of the mesh. The
// measured trade: docs/study/study.md. Cost: setting fields, O(1).
#ifndef SHELLSPACE_ACCURACY_H_
#define SHELLSPACE_ACCURACY_H_

#include <string>

#include "shellspace/eigenmodes.h"
#include "shellspace/extrapolation.h"
#include "shellspace/interpolation.h"
#include "shellspace/mean.h"
#include "shellspace/spline.h"
#include "shellspace/transport.h"

namespace shellspace {

enum class Accuracy { kPreview, kDefault, kReference };

// Set the tolerances and iteration caps of `options` to the preset (other fields are
// kept). kDefault restores the structs' defaults for those fields.
void ApplyAccuracy(Accuracy accuracy, InterpolationOptions* options);
// The means: as interpolation (their tolerance is relative to the gradient at the start).
void ApplyAccuracy(Accuracy accuracy, MeanOptions* options);
void ApplyAccuracy(Accuracy accuracy, ExtrapolationOptions* options);
void ApplyAccuracy(Accuracy accuracy, EigenmodeOptions* options);
// The spline's reduced-gradient tolerance (relative to the piecewise geodesic's):
// preview kSplinePreviewTolerance, default SplineOptions' (1e-4), reference
// kSplineReferenceTolerance with twice the iterations (its Gauss-Newton method has no
// rounding-floor rule to run on to). Its initializing geodesics: interpolation's
// preview tolerance (1e-4) and reference one (1e-10), SplineOptions' 1e-8 by default.
constexpr double kSplinePreviewTolerance = 1e-2;
constexpr double kSplineReferenceTolerance = 1e-7;
void ApplyAccuracy(Accuracy accuracy, SplineOptions* options);
// Its geodesics (from TransportOptions' own defaults, not InterpolationOptions') and
// its extrapolation steps.
void ApplyAccuracy(Accuracy accuracy, TransportOptions* options);

}  // namespace shellspace

#endif  // SHELLSPACE_ACCURACY_H_
