// shellspace energy UNDEFORMED DEFORMED: the elastic energy W[s, s~] and its split.
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "commands/commands.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/shape.h"

namespace shellspace {
namespace cli {
namespace {

struct EnergyArgs {
  std::string undeformed, deformed;
  MaterialOptions material;
  bool json = false;
};

void RunEnergy(const EnergyArgs& args) {
  const Material material = args.material.ToMaterial();
  const Shape shape = LoadShape(args.undeformed);
  const Positions deformed = LoadCompatiblePositions(args.deformed, shape.topology);
  for (const std::string& note : shape.notes) std::cerr << "shellspace: note: " << args.undeformed << ": " << note << "\n";
  const EnergySplit energy = ElasticEnergy(shape.topology, shape.positions, deformed, material);
  if (args.json) {
    const nlohmann::json out = {{"membrane", energy.membrane},
                                {"bending", energy.bending},
                                {"total", energy.total},
                                {"vertices", shape.topology.num_vertices},
                                {"faces", shape.topology.num_faces()}};
    std::cout << out.dump() << "\n";
  } else {
    std::printf("membrane  %.17g\nbending   %.17g\ntotal     %.17g\n", energy.membrane, energy.bending, energy.total);
    std::printf("(%d vertices, %d faces, mu %g, lambda %g, bending weight %g)\n", shape.topology.num_vertices,
                shape.topology.num_faces(), material.mu, material.lambda, material.bending_weight);
  }
}

}  // namespace

void RegisterEnergyCommand(CLI::App* app) {
  auto args = std::make_shared<EnergyArgs>();
  CLI::App* command = app->add_subcommand(
      "energy", "Elastic energy W[s, s~] = membrane + eta * bending of deforming UNDEFORMED into DEFORMED");
  command->add_option("UNDEFORMED", args->undeformed, "undeformed mesh s (OBJ or PLY)")->required();
  command->add_option("DEFORMED", args->deformed, "deformed mesh s~ with the same connectivity")->required();
  args->material.AddTo(command);
  command->add_flag("--json", args->json,
                    "print one JSON object {membrane, bending, total, vertices, faces}; bending is eta * W_bend");
  command->callback([args]() { RunEnergy(*args); });
}

}  // namespace cli
}  // namespace shellspace
