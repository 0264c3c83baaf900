#include <optional>
#include <string>

#include "commands/commands.h"
#include "commands/scene.h"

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

void AddTermsFlag(CLI::App* command, std::string* terms) {
  command->add_option("--terms", *terms, "energy terms: both or membrane (eta = 0)")
      ->check(CLI::IsMember({"both", "membrane"}))
      ->capture_default_str();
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

namespace shellspace {
namespace cli {

void AddAccuracyFlag(CLI::App* command, std::string* accuracy, std::function<void(Accuracy)> apply) {
  // CLI11 stores options in the order they were added, so the preset is applied before
  // the explicit --tolerance etc. added after this flag overwrite it.
  command
      ->add_option_function<std::string>(
          "--accuracy",
          [accuracy, apply](const std::string& value) {
            *accuracy = value;
            if (apply) apply(ParseName<Accuracy>(value, "accuracy"));
          },
          "preset of tolerances and iteration caps: preview (fast, loose), default, or reference (tightest "
          "certifiable: Newton runs on to its rounding floor); explicit tolerance flags win (docs/study/study.md)")
      ->check(CLI::IsMember(Names<Accuracy>()))
      ->default_str(*accuracy);
}

void ReadAccuracy(SceneReader& solver, std::string* accuracy, const std::function<void(Accuracy)>& apply) {
  if (!solver.Has("accuracy")) return;
  solver.Choice("accuracy", accuracy, Names<Accuracy>());
  if (apply) apply(ParseName<Accuracy>(*accuracy, "accuracy"));
}

namespace {

// --tolerance (relative to `scale`), --absolute-tolerance, --max-iterations. An
// explicit tolerance wins over the reference preset's continuation past it
// (`continue_to_floor`, may be null), in either order: the preset's flag is parsed first.
void AddStoppingFlags(CLI::App* command, double* relative, double* absolute, int* max_iterations,
                      bool* continue_to_floor, const std::string& scale) {
  auto explicit_tolerance = [continue_to_floor](const std::string&) {
    if (continue_to_floor) *continue_to_floor = false;
  };
  command->add_option("--tolerance", *relative, "stop at a residual <= this x " + scale)
      ->capture_default_str()
      ->each(explicit_tolerance);
  command->add_option("--absolute-tolerance", *absolute, "absolute floor of the tolerance")
      ->capture_default_str()
      ->each(explicit_tolerance);
  command->add_option("--max-iterations", *max_iterations, "per Newton solve")->capture_default_str();
}

void ReadStopping(SceneReader& solver, double* relative, double* absolute, int* max_iterations,
                  bool* continue_to_floor) {
  if (continue_to_floor && (solver.Has("tolerance") || solver.Has("absolute_tolerance"))) *continue_to_floor = false;
  solver.Number("tolerance", relative, 0.0);
  solver.Number("absolute_tolerance", absolute, 0.0);
  solver.Integer("max_iterations", max_iterations, 0);
}

}  // namespace

void AddToleranceFlags(CLI::App* command, InterpolationOptions* options) {
  AddStoppingFlags(command, &options->relative_tolerance, &options->absolute_tolerance, &options->max_iterations,
                   &options->continue_to_rounding_floor, "the EL residual of the linear blend");
}

void AddToleranceFlags(CLI::App* command, MeanOptions* options) {
  AddStoppingFlags(command, &options->relative_tolerance, &options->absolute_tolerance, &options->max_iterations,
                   &options->continue_to_rounding_floor, "the gradient's max-norm at the start");
}

void AddToleranceFlags(CLI::App* command, SplineOptions* options) {
  AddStoppingFlags(command, &options->relative_tolerance, &options->absolute_tolerance, &options->max_iterations,
                   nullptr, "the reduced gradient's max-norm at the piecewise geodesic");
}

void ReadTolerances(SceneReader& solver, InterpolationOptions* options) {
  ReadStopping(solver, &options->relative_tolerance, &options->absolute_tolerance, &options->max_iterations,
               &options->continue_to_rounding_floor);
}

void ReadTolerances(SceneReader& solver, MeanOptions* options) {
  ReadStopping(solver, &options->relative_tolerance, &options->absolute_tolerance, &options->max_iterations,
               &options->continue_to_rounding_floor);
}

void ReadTolerances(SceneReader& solver, SplineOptions* options) {
  ReadStopping(solver, &options->relative_tolerance, &options->absolute_tolerance, &options->max_iterations,
               nullptr);
}

}  // namespace cli
}  // namespace shellspace

namespace shellspace {
namespace cli {

nlohmann::json LevelsJson(int levels) {
  return levels == InterpolationOptions::kAutomaticLevels ? nlohmann::json("auto") : nlohmann::json(levels);
}

void AddLevelsFlag(CLI::App* command, int* levels, const std::string& automatic) {
  command
      ->add_option_function<std::string>(
          "--levels", [levels](const std::string& text) { *levels = ParseLevels(text, "--levels"); },
          "mesh levels of a multiresolution solve (1: the input mesh alone); auto: " +
              (automatic.empty() ? "1 below " + std::to_string(InterpolationOptions::kMultiresolutionMinVertices) +
                                       " vertices, else one more per fourfold size (coarsest level >= " +
                                       std::to_string(InterpolationOptions::kMultiresolutionMinVertices / 4) +
                                       " vertices)"
                                 : automatic))
      ->default_str(*levels == InterpolationOptions::kAutomaticLevels ? "auto" : std::to_string(*levels));
}

void ReadLevels(SceneReader& solver, int* levels) {
  if (!solver.Has("levels")) return;
  std::optional<int> value;
  solver.IntegerOrAuto("levels", &value, 1, kMaxLevels);
  *levels = value ? *value : InterpolationOptions::kAutomaticLevels;
}

}  // namespace cli
}  // namespace shellspace
