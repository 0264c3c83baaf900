// shellspace/names.h
//
// The names of the values of the option enums and of Termination: one table per
// enum, used wherever a value is spelled out (the command-line tool's flags, the
// scene files, summary.json, the study program). Names are lower case ASCII;
// CombineMethod's are the paper's A, B, C. Also the spelling of the options that are a
// number or "auto" (InterpolationOptions::levels), shared by the tool and the Python
// module.
#ifndef SHELLSPACE_NAMES_H_
#define SHELLSPACE_NAMES_H_

#include <optional>
#include <string>
#include <vector>

#include "shellspace/accuracy.h"
#include "shellspace/extrapolation.h"
#include "shellspace/interpolation.h"
#include "shellspace/termination.h"
#include "shellspace/transport.h"
#include "shellspace/types.h"

namespace shellspace {

// One entry of an enum's name table.
template <typename Enum>
struct NamedValue {
  Enum value;
  const char* name;
};

// The table of `Enum`, every value once, in declaration order. Defined for
// InterpolationSolver ("newton", "ceres"), HessianSource ("hand", "autodiff"),
// NewtonLinearSolver ("cholesky", "pcg"), FillOrdering ("auto", "amd", "metis",
// "nesdis"), CeresStrategy ("lm", "dogleg"), CeresLinearSolver ("suitesparse",
// "eigen", "cgnr"), InitialPath ("linear", "paper", "elastic", "rigid"),
// ExtrapolationSolver ("quasi-newton", "lu", "ceres"), FixedMotion ("hold", "linear"),
// CombineMethod ("A", "B", "C"), Accuracy ("preview", "default", "reference") and Termination
// ("converged", "rounding_floor", "stalled", "max_iterations", "line_search_failed",
// "rounding_floor_unverified", "singular", "degenerate", "gauge_rotated",
// "solver_failed").
template <typename Enum>
const std::vector<NamedValue<Enum>>& NameTable();

// The names of `Enum`'s values, in table order.
template <typename Enum>
std::vector<std::string> Names() {
  std::vector<std::string> names;
  for (const NamedValue<Enum>& entry : NameTable<Enum>()) names.push_back(entry.name);
  return names;
}

// The name of `value`.
template <typename Enum>
std::string NameOf(Enum value) {
  for (const NamedValue<Enum>& entry : NameTable<Enum>())
    if (entry.value == value) return entry.name;
  throw Error("NameOf: a value without a name");
}

// The value named `name`. Throws shellspace::Error("<what>: expected a, b or c, got
// '<name>'") for any other string.
template <typename Enum>
Enum ParseName(const std::string& name, const std::string& what) {
  std::string expected;
  const std::vector<NamedValue<Enum>>& table = NameTable<Enum>();
  for (std::size_t i = 0; i < table.size(); ++i) {
    if (table[i].name == name) return table[i].value;
    expected += (i == 0 ? "" : i + 1 == table.size() ? " or " : ", ") + std::string(table[i].name);
  }
  throw Error(what + ": expected " + expected + ", got '" + name + "'");
}

// A value that is a number or "auto": nullopt for "auto", else the whole text read as
// an integer (`integer`) or a number; otherwise throws Error("<where>: expected <what>
// or auto, got <text>"). Range checks are the caller's.
std::optional<double> ParseNumberOrAuto(const std::string& text, const std::string& where, const std::string& what,
                                        bool integer);

// InterpolationOptions::levels spelled out (the tool's --levels and scene key "levels",
// the Python module's levels=): "auto" (kAutomaticLevels) or an integer in [1,
// kMaxLevels]. Throws Error("<where>: ...") naming the range for anything else.
constexpr int kMaxLevels = 12;
int ParseLevels(const std::string& text, const std::string& where);

}  // namespace shellspace

#endif  // SHELLSPACE_NAMES_H_
