// The library's values the Python tests compare with where the command-line tool has
// no output of them: the gradients of W and the per-vertex dissipation of
// W[UNDEFORMED, DEFORMED] (default material), printed as one JSON object with every
// double at full precision (nlohmann's shortest round-trip form).
#include <iostream>

#include <nlohmann/json.hpp>

#include "shellspace/dissipation.h"
#include "shellspace/reference.h"
#include "shellspace/shape.h"

int main(int argc, char** argv) {
  using namespace shellspace;
  if (argc != 3) {
    std::cerr << "usage: " << argv[0] << " UNDEFORMED DEFORMED\n";
    return 2;
  }
  const Shape s = LoadShape(argv[1]);
  const Positions deformed = LoadCompatiblePositions(argv[2], s.topology);
  const Material material;
  reference::Selection selection;
  selection.hessians = false;
  const reference::Derivatives d = reference::ElasticEnergyDerivatives(s.topology, s.positions, deformed, material,
                                                                       selection);
  const LocalDissipation v =
      VertexDissipation(s.topology, FaceDissipation(s.topology, s.positions, deformed, material));
  auto list = [](const Eigen::VectorXd& x) { return std::vector<double>(x.data(), x.data() + x.size()); };
  std::cout << nlohmann::json{{"grad_undeformed", list(d.grad_undeformed)},
                              {"grad_deformed", list(d.grad_deformed)},
                              {"vertex_total", list(v.total)},
                              {"vertex_area", list(v.area)}}
                   .dump()
            << "\n";
  return 0;
}
