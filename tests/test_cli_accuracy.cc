// `--accuracy preview|default|reference` (accuracy.h) on the solving commands, end to
// end: the presets order the residuals, reference ends at the certified rounding floor,
// explicit tolerances win over a preset, scenes keep the preset.
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "cli_test_util.h"

namespace shellspace {
namespace {

using testing::RunTool;
using testing::ToolRun;

TEST(CliAccuracy, InterpolatePresetsOrderTheResidualAndAgreeOnThePath) {
  const nlohmann::json preview = testing::RunToolJson("interpolate --steps 2 --accuracy preview");
  const nlohmann::json standard = testing::RunToolJson("interpolate --steps 2");
  const nlohmann::json reference = testing::RunToolJson("interpolate --steps 2 --accuracy reference");
  ASSERT_FALSE(preview.empty() || standard.empty() || reference.empty());
  EXPECT_EQ(preview.at("accuracy"), "preview");
  EXPECT_EQ(standard.at("accuracy"), "default");
  EXPECT_EQ(reference.at("accuracy"), "reference");
  for (const nlohmann::json* j : {&preview, &standard, &reference}) EXPECT_TRUE(j->at("converged").get<bool>());
  // reference runs to the rounding floor and says so
  EXPECT_EQ(reference.at("termination"), "rounding_floor") << reference.at("message");
  const double el_preview = preview.at("el_residual"), el_default = standard.at("el_residual"),
               el_reference = reference.at("el_residual");
  EXPECT_LE(el_reference, el_default);
  EXPECT_LE(el_default, el_preview);
  EXPECT_LE(preview.at("iterations").get<int>(), standard.at("iterations").get<int>());
  // The path energy is stationary at the geodesic: its error is quadratic in the
  // path's, far below the preview's residual ratio.
  const double e = reference.at("path_energy");
  EXPECT_NEAR(preview.at("path_energy").get<double>(), e, 1e-8 * e);
  EXPECT_NEAR(standard.at("path_energy").get<double>(), e, 1e-12 * e);
}

TEST(CliAccuracy, ExplicitToleranceWinsOverThePreset) {
  // A loose explicit tolerance after (and before) the reference preset stops early.
  const nlohmann::json reference = testing::RunToolJson("interpolate --steps 2 --accuracy reference");
  for (const std::string order : {"--accuracy reference --tolerance 1e-3", "--tolerance 1e-3 --accuracy reference"}) {
    const nlohmann::json loose = testing::RunToolJson("interpolate --steps 2 " + order);
    ASSERT_FALSE(loose.empty() || reference.empty());
    EXPECT_LT(loose.at("iterations").get<int>(), reference.at("iterations").get<int>()) << order;
    EXPECT_GT(loose.at("el_residual").get<double>(), reference.at("el_residual").get<double>()) << order;
  }
}

TEST(CliAccuracy, ExtrapolatePreviewStopsEarlier) {
  const nlohmann::json preview = testing::RunToolJson("extrapolate --steps 2 --accuracy preview");
  const nlohmann::json reference = testing::RunToolJson("extrapolate --steps 2 --accuracy reference");
  ASSERT_FALSE(preview.empty() || reference.empty());
  ASSERT_EQ(preview.at("steps").size(), reference.at("steps").size());
  for (size_t i = 0; i < preview.at("steps").size(); ++i) {
    const nlohmann::json &p = preview.at("steps")[i], &r = reference.at("steps")[i];
    EXPECT_LT(p.at("iterations").get<int>(), r.at("iterations").get<int>()) << i;
    EXPECT_GE(p.at("residual").get<double>(), r.at("residual").get<double>()) << i;
  }
}

TEST(CliAccuracy, BadPresetIsAOneLineError) {
  const ToolRun run = RunTool("interpolate --accuracy bogus");
  EXPECT_NE(run.exit_code, 0);
  EXPECT_NE(run.err.find("accuracy"), std::string::npos) << run.err;
}

TEST(CliAccuracy, ScenesKeepThePreset) {
  const std::string scene = testing::TempDir() + "/scene.json";
  const nlohmann::json direct = testing::RunToolJson("interpolate --steps 2 --accuracy preview --save-scene " + scene);
  const nlohmann::json saved = nlohmann::json::parse(testing::ReadFile(scene));
  EXPECT_EQ(saved.at("solver").at("accuracy"), "preview");
  const nlohmann::json replayed = testing::RunToolJson("run " + scene);
  ASSERT_FALSE(direct.empty() || replayed.empty());
  EXPECT_EQ(replayed.at("accuracy"), "preview");
  EXPECT_EQ(replayed.at("iterations"), direct.at("iterations"));
  EXPECT_EQ(replayed.at("path_energy").get<double>(), direct.at("path_energy").get<double>());
}

}  // namespace
}  // namespace shellspace
