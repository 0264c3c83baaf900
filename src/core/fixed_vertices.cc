#include "shellspace/fixed_vertices.h"

#include <algorithm>

#include "shellspace/types.h"

namespace shellspace {

bool FixedVertices::Any() const { return std::find(mask.begin(), mask.end(), true) != mask.end(); }

void FixedVertices::Validate(int num_vertices, const std::string& where) const {
  if (!mask.empty() && static_cast<int>(mask.size()) != num_vertices)
    throw Error(where + ": the fixed-vertex mask has " + std::to_string(mask.size()) + " entries for " +
                std::to_string(num_vertices) + " vertices");
}

void FixedVertices::ValidateLinear(int num_vertices, const std::string& where) const {
  Validate(num_vertices, where);
  if (motion != FixedMotion::kLinear) throw Error(where + ": fixed vertices move linearly (FixedMotion::kLinear)");
  if (!mask.empty() && std::find(mask.begin(), mask.end(), false) == mask.end())
    throw Error(where + ": every vertex is fixed, nothing is left to solve for");
}

}  // namespace shellspace
