// shellspace energy UNDEFORMED DEFORMED: the elastic energy W[s, s~] and its split.
// Settings come from the flags or from a scene (task "energy", docs/scenes.md).
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "commands/commands.h"
#include "commands/scene.h"
#include "shellspace/elastic_energy.h"
#include "shellspace/shape.h"

namespace shellspace {
namespace cli {
namespace {

struct EnergySettings {
  std::vector<std::string> shapes;  // undeformed, deformed
  MaterialOptions material;
  std::string terms = "both";
  OutputSettings output;
  std::string save_scene;  // flags only: write these settings as a scene first
};

void ReadScene(SceneReader& scene, EnergySettings* s) {
  ReadShapes(scene, &s->shapes, 2);
  ReadMaterial(scene, &s->material, &s->terms);
  ReadOutput(scene, &s->output, true);
}

nlohmann::json WriteScene(const EnergySettings& s) {
  nlohmann::json scene = {{"task", "energy"}};
  WriteShapes(s.shapes, &scene);
  WriteMaterial(s.material, s.terms, &scene);
  WriteOutput(s.output, &scene);
  return scene;
}

int RunSettings(const EnergySettings& s) {
  const Terms terms = ParseTerms(s.terms);
  const Material material = EffectiveMaterial(s.material, terms, true, "energy");
  const Shape shape = LoadShape(s.shapes[0]);
  const Positions deformed = LoadCompatiblePositions(s.shapes[1], shape.topology);
  if (!s.save_scene.empty()) SaveScene(s.save_scene, WriteScene(s));
  for (const std::string& note : shape.notes) std::cerr << "shellspace: note: " << s.shapes[0] << ": " << note << "\n";
  ElasticEnergyOptions options;
  options.membrane = terms != Terms::kBending;
  const EnergySplit energy = ElasticEnergy(shape.topology, shape.positions, deformed, material, options);
  const int faces = shape.topology.num_faces();
  const nlohmann::json out = internal::EnergySummaryJson(shape.topology, energy, s.terms, options.membrane,
                                                         options.bending && material.bending_weight > 0.0);
  if (!s.output.dir.empty()) WriteSummary(s.output.dir, out);
  if (s.output.json) {
    std::cout << out.dump() << "\n";
  } else {
    std::printf("membrane  %.17g\nbending   %.17g\ntotal     %.17g\n", energy.membrane, energy.bending, energy.total);
    std::printf("(%d vertices, %d faces, mu %g, lambda %g, bending weight %g)\n", shape.topology.num_vertices, faces,
                material.mu, material.lambda, material.bending_weight);
    if (terms != Terms::kBoth) std::printf("terms: %s only\n", s.terms.c_str());
  }
  return 0;
}

}  // namespace

SceneTask EnergySceneTask() { return MakeSceneTask<EnergySettings>("energy"); }

void RegisterEnergyCommand(CLI::App* app) {
  auto s = std::make_shared<EnergySettings>();
  s->shapes.resize(2);
  CLI::App* command = app->add_subcommand(
      "energy", "Elastic energy W[s, s~] = membrane + eta * bending of deforming UNDEFORMED into DEFORMED");
  command->add_option("UNDEFORMED", s->shapes[0], "undeformed mesh s (OBJ or PLY)")->required();
  command->add_option("DEFORMED", s->shapes[1], "deformed mesh s~ with the same connectivity")->required();
  s->material.AddTo(command);
  command->add_option("--terms", s->terms, "energy terms: both, membrane (eta = 0) or bending (eta * W_bend only)")
      ->check(CLI::IsMember({"both", "membrane", "bending"}))
      ->capture_default_str();
  command->add_flag("--json", s->output.json,
                    "print one JSON object {membrane, bending, total, vertices, faces, terms, model}; bending is "
                    "eta * W_bend");
  command->add_option("--out", s->output.dir, "also write DIR/summary.json (with the model sizes)");
  command->add_option("--save-scene", s->save_scene, "write these settings as a scene file (docs/scenes.md), then run");
  command->callback([s]() { RunSettings(*s); });
}

}  // namespace cli
}  // namespace shellspace
