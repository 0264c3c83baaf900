// Subcommands of the shellspace tool and the options they share.
#ifndef SHELLSPACE_APPS_COMMANDS_COMMANDS_H_
#define SHELLSPACE_APPS_COMMANDS_COMMANDS_H_

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "shellspace/elastic_energy.h"
#include "shellspace/material.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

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

// Thrown by a subcommand that has reported its failure itself (message printed,
// outputs written) and only needs main to exit with `exit_code`.
struct CommandFailed {
  int exit_code;
};

// Input shapes that share one connectivity, read from files (notes printed to stderr).
struct InputShapes {
  Topology topology;
  std::vector<Positions> shapes;
  std::string extension;  // of the first file: outputs are written in that format
};
InputShapes LoadInputShapes(const std::vector<std::string>& paths);

// The fixed-vertex mask from --fixed FILE (empty path: no fixed vertex).
std::vector<bool> LoadFixedMask(const std::string& path, int num_vertices);

// {"membrane", "bending", "total"} of an energy split.
nlohmann::json EnergyJson(const EnergySplit& energy);

// Writes DIR/summary.json (pretty, full precision) atomically.
void WriteSummary(const std::string& folder, const nlohmann::json& summary);

// The process's peak resident memory so far, in MB.
double PeakMemoryMegabytes();

// One-line progress messages to stderr, or nothing when quiet.
std::function<void(const std::string&)> ProgressPrinter(bool quiet);

void RegisterEnergyCommand(CLI::App* app);
void RegisterInterpolateCommand(CLI::App* app);
void RegisterExtrapolateCommand(CLI::App* app);
void RegisterRunCommand(CLI::App* app);  // run.cc: scene files (scene.h)

// Schild's ladder commands (transport.cc): plain settings, filled from the flags or by
// a scene reader, and a Run function each (exit code 0, or 3 when a solve did not
// converge; outputs are still written). Empty shape paths run the shipped example.
struct LadderSettings {
  int steps = 4;           // K of each parallelogram's diagonals (even)
  double epsilon = 1.0;    // variation scale while transported
  MaterialOptions material;
  std::string fixed;       // vertex index file ("" none)
  std::string solver = "newton";  // geodesics: newton or ceres
  std::optional<double> absolute_tolerance;  // geodesics' EL floor (default: TransportOptions')
  bool warm_start = true;
  bool reuse_factorization = false;  // extrapolation steps
  std::string out;         // output folder ("" none)
  bool json = false, quiet = false;
};
struct TransportSettings {
  std::string base, target, variation;
  int rungs = 4;           // N: steps of the geodesic base -> target
  LadderSettings ladder;
};
int RunTransport(const TransportSettings& settings);
struct CombineSettings {
  std::string shape, first, second;  // s, s', s''
  std::string method = "all";        // A, B, C or all
  int rungs = 4;
  LadderSettings ladder;
};
int RunCombine(const CombineSettings& settings);
struct HolonomySettings {
  std::array<std::string, 3> vertices;
  std::string variation;
  int edge_steps = 2;
  // K = 2, eps = 0.1, Ceres (Newton's line search stalls on the tiny energies of short
  // geodesics on small meshes), whose Gauss-Newton stalls near EL 3e-9 there: floor 5e-9.
  LadderSettings ladder = [] {
    LadderSettings defaults;
    defaults.steps = 2;
    defaults.epsilon = 0.1;
    defaults.solver = "ceres";
    defaults.absolute_tolerance = 5e-9;
    return defaults;
  }();
};
int RunHolonomy(const HolonomySettings& settings);
void RegisterTransportCommands(CLI::App* app);  // transport, combine, holonomy

// Metric eigenmodes and shooting along them (modes.cc).
struct ModesSettings {
  std::string shape;        // "" runs the example (data/hexagon_bump.obj)
  int modes = 6;
  bool plain = false;       // G v = lambda v instead of the lumped-mass generalized problem
  std::string hessian = "hand";  // hand or autodiff
  int shoot_mode = -1;      // shoot along this mode (0-based; -1: none)
  double amplitude = 0.1;   // |v|_M of the shot's initial velocity
  int shoot_steps = 10;     // Exponential steps K
  MaterialOptions material;
  std::string out;
  bool json = false, quiet = false;
};
int RunModes(const ModesSettings& settings);
void RegisterModesCommand(CLI::App* app);

}  // namespace cli
}  // namespace shellspace

#endif  // SHELLSPACE_APPS_COMMANDS_COMMANDS_H_
