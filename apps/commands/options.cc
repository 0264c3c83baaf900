#include "commands/commands.h"

namespace shellspace {
namespace cli {

void MaterialOptions::AddTo(CLI::App* command) {
  command->add_option("--mu", mu, "membrane shear weight mu (> 0)")->capture_default_str();
  command->add_option("--lambda", lambda, "membrane area weight lambda (> 0)")->capture_default_str();
  auto* eta = command->add_option("--bending-weight", bending_weight,
                                  "bending weight eta relative to the membrane (>= 0; default " +
                                      std::to_string(Material().bending_weight) + ")");
  auto* delta = command->add_option("--thickness", thickness, "shell thickness delta (>= 0), sets eta = delta^2");
  eta->excludes(delta);
}

Material MaterialOptions::ToMaterial() const {
  Material material;
  material.mu = mu;
  material.lambda = lambda;
  if (bending_weight) material.bending_weight = *bending_weight;
  if (thickness) {
    if (!(*thickness >= 0.0)) throw Error("--thickness must be >= 0");
    material = Material::FromThickness(*thickness, mu, lambda);
  }
  material.Validate();
  return material;
}

}  // namespace cli
}  // namespace shellspace
