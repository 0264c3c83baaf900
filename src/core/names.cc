#include "shellspace/names.h"

#include <exception>

namespace shellspace {

// Explicit specializations, one table per enum.
#define SHELLSPACE_NAME_TABLE(Enum, ...)                          \
  template <>                                                     \
  const std::vector<NamedValue<Enum>>& NameTable<Enum>() {        \
    static const std::vector<NamedValue<Enum>> table{__VA_ARGS__}; \
    return table;                                                 \
  }

SHELLSPACE_NAME_TABLE(InterpolationSolver, {InterpolationSolver::kNewton, "newton"},
                      {InterpolationSolver::kCeresTrustRegion, "ceres"})
SHELLSPACE_NAME_TABLE(HessianSource, {HessianSource::kHandDerived, "hand"}, {HessianSource::kAutodiff, "autodiff"})
SHELLSPACE_NAME_TABLE(NewtonLinearSolver, {NewtonLinearSolver::kCholesky, "cholesky"},
                      {NewtonLinearSolver::kBlockPcg, "pcg"})
SHELLSPACE_NAME_TABLE(FillOrdering, {FillOrdering::kAutomatic, "auto"}, {FillOrdering::kAmd, "amd"},
                      {FillOrdering::kMetis, "metis"}, {FillOrdering::kNestedDissection, "nesdis"})
SHELLSPACE_NAME_TABLE(CeresStrategy, {CeresStrategy::kLevenbergMarquardt, "lm"}, {CeresStrategy::kDogleg, "dogleg"})
SHELLSPACE_NAME_TABLE(CeresLinearSolver, {CeresLinearSolver::kSuiteSparseCholesky, "suitesparse"},
                      {CeresLinearSolver::kEigenSparseCholesky, "eigen"}, {CeresLinearSolver::kCgnr, "cgnr"})
SHELLSPACE_NAME_TABLE(InitialPath, {InitialPath::kLinear, "linear"}, {InitialPath::kPaperScheme, "paper"},
                      {InitialPath::kElasticAverages, "elastic"}, {InitialPath::kRigidBlend, "rigid"})
SHELLSPACE_NAME_TABLE(ExtrapolationSolver, {ExtrapolationSolver::kQuasiNewton, "quasi-newton"},
                      {ExtrapolationSolver::kNewtonLU, "lu"}, {ExtrapolationSolver::kCeresLeastSquares, "ceres"})
SHELLSPACE_NAME_TABLE(FixedMotion, {FixedMotion::kHold, "hold"}, {FixedMotion::kLinear, "linear"})
SHELLSPACE_NAME_TABLE(CombineMethod, {CombineMethod::kParallelogram, "A"}, {CombineMethod::kSecondAlongFirst, "B"},
                      {CombineMethod::kFirstAlongSecond, "C"})
SHELLSPACE_NAME_TABLE(Accuracy, {Accuracy::kPreview, "preview"}, {Accuracy::kDefault, "default"},
                      {Accuracy::kReference, "reference"})
SHELLSPACE_NAME_TABLE(Termination, {Termination::kConverged, "converged"},
                      {Termination::kRoundingFloor, "rounding_floor"}, {Termination::kStalled, "stalled"},
                      {Termination::kMaxIterations, "max_iterations"},
                      {Termination::kTimeLimit, "time_limit"},
                      {Termination::kLineSearchFailed, "line_search_failed"},
                      {Termination::kRoundingFloorUnverified, "rounding_floor_unverified"},
                      {Termination::kSingular, "singular"}, {Termination::kDegenerate, "degenerate"},
                      {Termination::kGaugeRotated, "gauge_rotated"}, {Termination::kSolverFailed, "solver_failed"})

#undef SHELLSPACE_NAME_TABLE

std::optional<double> ParseNumberOrAuto(const std::string& text, const std::string& where, const std::string& what,
                                        bool integer) {
  if (text == "auto") return std::nullopt;
  try {
    size_t used = 0;
    const double value = integer ? std::stoi(text, &used) : std::stod(text, &used);
    if (used == text.size()) return value;
  } catch (const std::exception&) {
  }
  throw Error(where + ": expected " + what + " or auto, got " + text);
}

int ParseLevels(const std::string& text, const std::string& where) {
  const std::string range = "[1, " + std::to_string(kMaxLevels) + "]";
  const std::optional<double> value = ParseNumberOrAuto(text, where, "an integer in " + range, true);
  if (!value) return InterpolationOptions::kAutomaticLevels;
  if (*value < 1 || *value > kMaxLevels) throw Error(where + ": must be in " + range + " or auto, got " + text);
  return static_cast<int>(*value);
}

}  // namespace shellspace
