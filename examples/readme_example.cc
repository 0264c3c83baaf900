#include <cstdio>
#include <string>

#include <shellspace/shellspace.h>  // every public header

int main(int argc, char** argv) {
  using namespace shellspace;
  const std::string data = argc > 1 ? argv[1] : "data";
  const Shape flat = LoadShape(data + "/plate.obj");  // a mesh and its topology
  const Positions bent = LoadCompatiblePositions(data + "/plate_bent.obj", flat.topology);
  const Material material;  // mu = lambda = 1, eta = 1e-3
  const EnergySplit w = ElasticEnergy(flat.topology, flat.positions, bent, material);
  InterpolationReport report;
  const Path path = Interpolate(flat.topology, flat.positions, bent, 4, material, InterpolationOptions(), &report);
  WriteMesh("midpoint.obj", path[2], flat.topology.faces);
  std::printf("W = %.6g, geodesic E = %.6g (%s)\n", w.total, report.path_energy,
              NameOf(report.termination).c_str());
  return report.converged ? 0 : 1;
}
