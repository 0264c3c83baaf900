// shellspace/accuracy.h
//
// Named points of the speed-accuracy curve of shellspace's solvers. A preset sets the
// stopping tolerances and iteration caps of a solver's options; everything else
// (solver, linear solver, K, mesh) is left as the caller chose it. The discretization
// error (time steps K, mesh resolution) is the user's choice and is not changed by a
// preset: docs/study/study.md measures it next to the solver error.
//
//  - kPreview: loose tolerances for interactive exploration. Interpolation stops at
//    an Euler-Lagrange (EL) residual of 1e-4 of the linear blend's; extrapolation at
//    1e-6 of the predictor's residual; eigenmodes at a Ritz tolerance of 1e-6.
//  - kDefault: the options structs' defaults (InterpolationOptions: EL 1e-10 relative,
//    1e-12 absolute; ExtrapolationOptions: 1e-12 relative; EigenmodeOptions 1e-10;
//    TransportOptions: as it documents).
//  - kReference: the tightest residual the solvers can certify: relative and absolute
//    tolerances 0, so Newton (interpolation, extrapolation) runs until its rounding
//    floor (interpolation.h, extrapolation.h) and reports "converged to the rounding
//    floor"; more iterations allowed. Eigenmodes: Ritz tolerance 1e-14.
//
// Measured (docs/study/study.md, full run of scripts/study.sh on 2026-12-15 on the
// shared 2-core machine; errors against the reference preset of the same scene, K and
// mesh: relative path-energy error, the midpoint's max vertex distance over the
// bounding-box diagonal):
//    faces neutral -> smile (7118 vertices), K = 8:
//      preview   12.5 s, energy 2.6e-11, midpoint 5.8e-7 (1 Newton iteration on K = 8);
//      default   21.1 s, energy 0, midpoint 2e-16: Newton ends at its rounding floor,
//      reference 21.2 s, the same iterates.
//    plate -> bent plate (1681 vertices), K = 4: preview energy 2.5e-13, midpoint
//      2.3e-8 (2 Newton iterations instead of 3); default = reference.
//    one extrapolation step on the faces: preview 8 iterations, energy 5.4e-9, shape
//      3.2e-10; default 12 iterations, at the reference.
//    For comparison, the discretization errors are far larger: faces K = 8 against
//      K = 32: energy 9.2e-5, midpoint 2.6e-5; plate 6561 against 103041 vertices
//      (K = 2): energy 7.6e-3, midpoint 1.1e-4.
// So the default is the cheapest setting that reaches the rounding floor on these
// scenes (one Newton iteration, quadratic, separates it from preview), and preview is
// the choice when 1e-6 of the diagonal is enough.
#ifndef SHELLSPACE_ACCURACY_H_
#define SHELLSPACE_ACCURACY_H_

#include <string>

#include "shellspace/eigenmodes.h"
#include "shellspace/extrapolation.h"
#include "shellspace/interpolation.h"
#include "shellspace/transport.h"

namespace shellspace {

enum class Accuracy { kPreview, kDefault, kReference };

// Set the tolerances and iteration caps of `options` to the preset (other fields are
// kept). kDefault restores the structs' defaults for those fields.
void ApplyAccuracy(Accuracy accuracy, InterpolationOptions* options);
void ApplyAccuracy(Accuracy accuracy, ExtrapolationOptions* options);
void ApplyAccuracy(Accuracy accuracy, EigenmodeOptions* options);
// Its geodesics (from TransportOptions' own defaults, not InterpolationOptions') and
// its extrapolation steps.
void ApplyAccuracy(Accuracy accuracy, TransportOptions* options);

}  // namespace shellspace

#endif  // SHELLSPACE_ACCURACY_H_
