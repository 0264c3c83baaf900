// Uses the installed shellspace: reads a mesh (CGAL-based I/O inside the library),
// adds W[rest, x] to its own Ceres problem through the embedding API, checks the cost
// against ElasticEnergy and lets Ceres (SuiteSparse) reduce it. Exit code 0 on success.
#include <cmath>
#include <cstdio>
#include <exception>

#include <ceres/ceres.h>
#include <shellspace/shellspace.h>

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: consumer PLATE_MESH\n");
    return 2;
  }
  try {
    const shellspace::Shape rest = shellspace::LoadShape(argv[1]);
    shellspace::Positions undeformed = rest.positions;
    shellspace::Positions x = shellspace::BendPlate(rest.positions, 1.0);
    const shellspace::Material material{1.0, 1.0, 1e-2};
    const double expected = shellspace::ElasticEnergy(rest.topology, undeformed, x, material).total;

    ceres::Problem problem;
    shellspace::ElasticTermsOptions options;
    options.variables = shellspace::ShapeVariables::kDeformed;
    const shellspace::ElasticTerms terms =
        shellspace::AddElasticTerms(&problem, rest.topology, undeformed.data(), x.data(), material, options);
    const double added = shellspace::EvaluateElasticTerms(problem, terms).energy.total;

    ceres::Solver::Options solver;
    solver.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;
    solver.max_num_iterations = 5;
    ceres::Solver::Summary summary;
    ceres::Solve(solver, &problem, &summary);
    const double after = shellspace::EvaluateElasticTerms(problem, terms).energy.total;

    std::printf("W before %.17g (ElasticEnergy %.17g), after 5 iterations %.6g\n", added, expected, after);
    const bool ok = expected > 0.0 && std::abs(added - expected) <= 1e-12 * expected && after < 0.5 * expected;
    std::printf("%s\n", ok ? "OK" : "FAILED");
    return ok ? 0 : 1;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "consumer: %s\n", e.what());
    return 1;
  }
}
