// Subcommands of the shellspace tool and the options they share.
#ifndef SHELLSPACE_APPS_COMMANDS_COMMANDS_H_
#define SHELLSPACE_APPS_COMMANDS_COMMANDS_H_

#include <optional>

#include <CLI/CLI.hpp>

#include "shellspace/material.h"

namespace shellspace {
namespace cli {

// --mu, --lambda, --bending-weight ETA | --thickness DELTA (eta = delta^2).
struct MaterialOptions {
  double mu = Material().mu;
  double lambda = Material().lambda;
  std::optional<double> bending_weight;
  std::optional<double> thickness;

  void AddTo(CLI::App* command);
  // The validated material (defaults: see shellspace/material.h).
  Material ToMaterial() const;
};

void RegisterEnergyCommand(CLI::App* app);
void RegisterInterpolateCommand(CLI::App* app);
void RegisterExtrapolateCommand(CLI::App* app);

}  // namespace cli
}  // namespace shellspace

#endif  // SHELLSPACE_APPS_COMMANDS_COMMANDS_H_
