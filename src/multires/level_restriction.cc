#include "multires/level_restriction.h"

#include <utility>

namespace shellspace {

MeshLevel RestrictLevel(const MeshLevel& fine, std::vector<int> fine_vertex, const Faces& faces) {
  MeshLevel coarse;
  const int n = static_cast<int>(fine_vertex.size());
  coarse.topology = Topology::FromFaces(faces, n);
  for (const Positions& shape : fine.shapes) {
    Positions rows(n, 3);
    for (int i = 0; i < n; ++i) rows.row(i) = shape.row(fine_vertex[i]);
    coarse.shapes.push_back(std::move(rows));
  }
  coarse.fixed.motion = fine.fixed.motion;
  if (!fine.fixed.mask.empty()) {
    coarse.fixed.mask.resize(n);
    for (int i = 0; i < n; ++i) coarse.fixed.mask[i] = fine.fixed.mask[fine_vertex[i]];
  }
  coarse.fine_vertex = std::move(fine_vertex);
  return coarse;
}

}  // namespace shellspace
