#include "shellspace/path_statistics.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "shellspace/bending_cost.h"

namespace shellspace {
namespace {

// The largest value after dropping the largest floor(omit_fraction * n) of them.
double MaxWithoutWorst(std::vector<double> values, double omit_fraction) {
  if (values.empty()) return 0.0;
  const size_t omit = static_cast<size_t>(std::floor(omit_fraction * values.size()));
  const size_t keep = std::max<size_t>(values.size() - omit, 1);
  std::nth_element(values.begin(), values.begin() + (keep - 1), values.end());
  return *std::max_element(values.begin(), values.begin() + keep);
}

double EdgeLength(const Positions& p, int a, int b) { return (p.row(a) - p.row(b)).norm(); }

double HingeAngle(const Positions& p, const Hinge& h) {
  const Eigen::Vector3d x[4] = {p.row(h.i).transpose(), p.row(h.j).transpose(), p.row(h.k).transpose(),
                                p.row(h.l).transpose()};
  return DihedralAngle(x[0].data(), x[1].data(), x[2].data(), x[3].data());
}

}  // namespace

LinearDeviation PathLinearDeviation(const Topology& topology, const Path& path, double omit_fraction) {
  if (path.size() < 3)
    throw Error("PathLinearDeviation: a path of " + std::to_string(path.size()) + " shapes has no inner shape");
  if (!(omit_fraction >= 0.0 && omit_fraction < 1.0))
    throw Error("PathLinearDeviation: omit_fraction must be in [0, 1), got " + std::to_string(omit_fraction));
  for (const Positions& p : path)
    if (p.rows() != topology.num_vertices)
      throw Error("PathLinearDeviation: a shape has " + std::to_string(p.rows()) + " vertices, the topology " +
                  std::to_string(topology.num_vertices));
  const int K = static_cast<int>(path.size()) - 1;
  const Positions& first = path.front();
  const Positions& last = path.back();
  std::vector<double> lengths(topology.edges.size(), 0.0), angles(topology.hinges.size(), 0.0);
  for (size_t e = 0; e < topology.edges.size(); ++e) {
    const auto [a, b] = topology.edges[e];
    const double l0 = EdgeLength(first, a, b), l1 = EdgeLength(last, a, b);
    if (!(l0 > 0.0 && l1 > 0.0))
      throw Error("PathLinearDeviation: edge (" + std::to_string(a) + ", " + std::to_string(b) +
                  ") has zero length at an end of the path");
    for (int k = 1; k < K; ++k) {
      const double t = double(k) / K;
      const double linear = (1 - t) * l0 + t * l1;
      lengths[e] = std::max(lengths[e], std::abs(EdgeLength(path[k], a, b) - linear) / linear);
    }
  }
  for (size_t h = 0; h < topology.hinges.size(); ++h) {
    const double t0 = HingeAngle(first, topology.hinges[h]), t1 = HingeAngle(last, topology.hinges[h]);
    for (int k = 1; k < K; ++k) {
      const double t = double(k) / K;
      angles[h] = std::max(angles[h], std::abs(HingeAngle(path[k], topology.hinges[h]) - ((1 - t) * t0 + t * t1)));
    }
  }
  LinearDeviation d;
  d.omit_fraction = omit_fraction;
  d.edges = static_cast<int>(lengths.size());
  d.hinges = static_cast<int>(angles.size());
  d.inner_shapes = K - 1;
  d.max_length = lengths.empty() ? 0.0 : *std::max_element(lengths.begin(), lengths.end());
  d.max_angle = angles.empty() ? 0.0 : *std::max_element(angles.begin(), angles.end());
  d.max_length_without_worst = MaxWithoutWorst(lengths, omit_fraction);
  d.max_angle_without_worst = MaxWithoutWorst(angles, omit_fraction);
  return d;
}

}  // namespace shellspace
