// shellspace distances SHAPE... [--list FILE] --steps K: the matrix of discrete geodesic
// distances between the shapes of a collection (shellspace/distances.h).
// Settings come from the flags or from a scene (task "distances", docs/scenes.md).
#include <cstdio>
#include <iostream>
#include <memory>
#include <string>

#include "commands/collection_run.h"
#include "commands/commands.h"
#include "commands/scene.h"
#include "io/file_io.h"
#include "shellspace/distances.h"

namespace shellspace {
namespace cli {
namespace {

struct DistancesSettings {
  CollectionInputs inputs;
  int steps = 4;
  bool both_directions = false;
  MaterialOptions material;
  std::string terms = "both";
  FixedSettings fixed;
  OutputSettings output;
  std::string accuracy = "default";  // preset applied to `options.interpolation` (accuracy.h)
  // interpolation: tolerances, max_iterations, num_threads (per pair); num_workers.
  DistanceMatrixOptions options;
  std::string where = "distances";  // names the source in errors
};

void ReadScene(SceneReader& scene, DistancesSettings* s) {
  ReadCollection(scene, &s->inputs);
  scene.Integer("steps", &s->steps, 1, 100000);
  scene.Bool("both_directions", &s->both_directions);
  ReadMaterial(scene, &s->material, &s->terms);
  ReadFixed(scene, &s->fixed);
  SceneReader solver = scene.Object("solver");
  ReadAccuracy(solver, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->options.interpolation); });
  ReadTolerances(solver, &s->options.interpolation);
  ReadLevels(solver, &s->options.interpolation.levels);
  solver.Integer("threads", &s->options.interpolation.num_threads, 1, 256);
  solver.Integer("workers", &s->options.num_workers, 0, 256);
  solver.Finish();
  ReadOutput(scene, &s->output, true);
}

// Row i, column j: from shape i to shape j; full precision.
std::string Csv(const Eigen::MatrixXd& matrix) {
  std::string text;
  char cell[40];
  for (Eigen::Index i = 0; i < matrix.rows(); ++i) {
    for (Eigen::Index j = 0; j < matrix.cols(); ++j) {
      std::snprintf(cell, sizeof(cell), "%s%.17g", j ? "," : "", matrix(i, j));
      text += cell;
    }
    text += "\n";
  }
  return text;
}

// "N of M pairs did not converge; first: I -> J: MESSAGE".
std::string UnconvergedMessage(const DistanceMatrix& d) {
  int failed = 0;
  const DistancePair* first = nullptr;
  for (const DistancePair& p : d.pairs)
    if (!p.converged) failed += 1, first = first ? first : &p;
  char residual[40];
  std::snprintf(residual, sizeof(residual), "%.3g", first->el_residual);
  return std::to_string(failed) + " of " + std::to_string(d.pairs.size()) + " pairs did not converge; first: " +
         std::to_string(first->from) + " -> " + std::to_string(first->to) + " (EL residual " + residual +
         "): " + first->message;
}

int RunSettings(const DistancesSettings& s) {
  if (s.steps < 1) throw Error("--steps must be >= 1, got " + std::to_string(s.steps));
  const std::vector<std::string> paths = s.inputs.Paths();
  if (paths.size() < 2)
    throw Error(s.where + ": need at least 2 shapes (SHAPE... or --list FILE), got " + std::to_string(paths.size()));
  const Material material = EffectiveMaterial(s.material, ParseTerms(s.terms), false, s.where);
  const InputShapes in = LoadInputShapes(paths);
  DistanceMatrixOptions options = s.options;
  options.num_steps = s.steps;
  options.both_directions = s.both_directions;
  options.interpolation.fixed.mask = ResolveFixedMask(s.fixed, in.topology, in.shapes[0], s.where);
  // The pairs over the MPI ranks (or here), journaled in --out; progress from rank 0.
  const CollectionRun run("distances", "pair", s.output);
  options.num_workers = run.WorkersPerRank(options.num_workers, options.interpolation.num_threads);
  options.items = run.items();
  options.cancelled = run.cancelled();
  DistanceMatrix d;
  try {
    d = ComputeDistanceMatrix(in.topology, in.shapes, material, options);
  } catch (const Cancelled& stop) {
    return run.Stopped(stop);
  }
  if (!run.root()) return 0;
  std::vector<std::string> files;
  const std::string out = OutputFolder(s.output.dir, d.converged, s.output.keep_unconverged);
  if (!out.empty()) {
    CreateOutputFolder(out);
    internal::WriteTextFileAtomically(out + "/energies.csv", Csv(d.energies));
    internal::WriteTextFileAtomically(out + "/distances.csv", Csv(d.distances));
    files = {"energies.csv", "distances.csv"};
  }
  std::vector<std::string> shapes;
  for (const std::string& path : paths) shapes.push_back(AbsolutePath(path));
  const nlohmann::json summary = internal::DistancesSummaryJson(
      options, d, shapes, {in.topology, options.interpolation.fixed.mask, material, s.terms, "", s.accuracy, files});
  if (!out.empty()) WriteSummary(out, summary);
  if (s.output.json) {
    std::cout << summary.dump() << "\n";
  } else {
    const int n = static_cast<int>(paths.size());
    const int ranks = distributed::Communicator::World().size();
    std::printf("%d shapes, %zu pairs (%s), K = %d, %s%d workers, %.2f s\n", n, d.pairs.size(),
                s.both_directions ? "both directions" : "i < j, matrix symmetric", s.steps,
                ranks > 1 ? (std::to_string(ranks) + " ranks x ").c_str() : "", d.num_workers, d.seconds);
    std::printf("distances sqrt(E), row i -> column j:\n");
    for (int i = 0; i < n; ++i) {
      std::printf("%3d ", i);
      for (int j = 0; j < n; ++j) std::printf(" %12.6g", d.distances(i, j));
      std::printf("\n");
    }
    if (s.both_directions) std::printf("asymmetry max |E_ij - E_ji| / max E: %.3g\n", d.asymmetry);
    if (!out.empty()) std::printf("wrote energies.csv, distances.csv and summary.json to %s\n", out.c_str());
  }
  run.Finished();
  if (!d.converged)
    return ReportUnconverged("distance matrix", UnconvergedMessage(d), s.output.dir, s.output.keep_unconverged);
  return 0;
}

}  // namespace

SceneTask DistancesSceneTask() { return MakeSceneTask<DistancesSettings>("distances"); }

void RegisterDistancesCommand(CLI::App* app) {
  auto s = std::make_shared<DistancesSettings>();
  CLI::App* command = app->add_subcommand(
      "distances",
      "Distance matrix of a collection: for every pair, the K-step discrete geodesic, its energy E, distance "
      "sqrt(E) and length; one direction (i < j) unless --both-directions.");
  s->inputs.AddTo(command, "the shapes (OBJ or PLY), one connectivity");
  command->add_option("--steps,-K", s->steps, "number of steps K of each geodesic")->capture_default_str();
  command->add_flag("--both-directions", s->both_directions,
                    "solve j -> i too (W is not symmetric) and report the asymmetry");
  s->material.AddTo(command);
  AddAccuracyFlag(command, &s->accuracy, [s](Accuracy a) { ApplyAccuracy(a, &s->options.interpolation); });
  AddTermsFlag(command, &s->terms);
  AddFixedFlags(command, &s->fixed,
                "file of zero-based vertex indices held in every path's inner shapes at their linear blend");
  AddToleranceFlags(command, &s->options.interpolation);
  AddLevelsFlag(command, &s->options.interpolation.levels);
  command->add_option("--threads", s->options.interpolation.num_threads, "solver threads of each pair")
      ->capture_default_str();
  command->add_option("--workers", s->options.num_workers,
                      "pairs solved at once per rank (0: hardware threads / --threads / ranks on the machine); the results do "
                      "not depend on it")
      ->capture_default_str();
  AddOutputFlags(command, &s->output,
                 "write DIR/energies.csv, DIR/distances.csv and DIR/summary.json (and the journal "
                 "DIR/distances.journal as the pairs finish)",
                 "per-pair");
  AddResumeFlag(command, &s->output.resume, "distances");
  SetRunCallback(command, s);
}

}  // namespace cli
}  // namespace shellspace
