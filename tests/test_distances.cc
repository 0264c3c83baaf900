// Distance matrices (shellspace/distances.h): zero diagonal, agreement with independent
// interpolations, the triangle inequality, independence of the number of workers, the
// asymmetry of both directions, progress, and bad input.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "shellspace/distances.h"
#include "shellspace/interpolation.h"
#include "shellspace/procedural.h"
#include "shellspace/vertex_selection.h"

namespace shellspace {
namespace {

// A 7 x 7-vertex plate flat, bent along x, bent along y and twisted.
struct Collection {
  Topology topology;
  std::vector<Positions> shapes;
  Material material{1.0, 1.0, 1e-2};
};

Collection Plates() {
  const TriangleMesh plate = MakePlate(6, 6);
  return {Topology::FromFaces(plate.faces, plate.vertices.rows()),
          {plate.vertices, BendPlate(plate.vertices, 0.8), BendPlate(plate.vertices, 0.0, 0.6),
           TwistPlate(plate.vertices, 0.7)}};
}

TEST(DistanceMatrix, DiagonalIsZeroAndEntriesAreTheGeodesicsOfIndependentInterpolations) {
  const Collection c = Plates();
  DistanceMatrixOptions options;
  options.num_steps = 4;
  const DistanceMatrix d = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  const int n = static_cast<int>(c.shapes.size());
  ASSERT_TRUE(d.converged);
  ASSERT_EQ(d.pairs.size(), 6u);
  EXPECT_EQ(d.pair_asymmetry.size(), 0);
  EXPECT_EQ(d.asymmetry, 0.0);
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(d.energies(i, i), 0.0);
    EXPECT_EQ(d.distances(i, i), 0.0);
    EXPECT_EQ(d.lengths(i, i), 0.0);
  }
  // An independent solve of each pair, to a tolerance a thousand times tighter: the
  // entries agree to the solver tolerance (E is stationary, so its error is far smaller).
  InterpolationOptions tight;
  tight.relative_tolerance = 1e-13;
  for (const DistancePair& p : d.pairs) {
    SCOPED_TRACE(std::to_string(p.from) + " -> " + std::to_string(p.to));
    ASSERT_LT(p.from, p.to);
    InterpolationReport r;
    const Path path = Interpolate(c.topology, c.shapes[p.from], c.shapes[p.to], 4, c.material, tight, &r);
    ASSERT_TRUE(r.converged) << r.message;
    EXPECT_NEAR(p.energy, r.path_energy, 1e-10 * r.path_energy);
    EXPECT_NEAR(p.length, r.length, 1e-10 * r.length);
    EXPECT_GT(p.energy, 0.0);
    EXPECT_EQ(p.distance, std::sqrt(p.energy));
    EXPECT_LE(p.length, p.distance * (1 + 1e-12));  // E >= L^2
    EXPECT_GT(p.iterations, 0);
    // One direction: both entries are this pair's.
    for (const auto& [i, j] : {std::pair{p.from, p.to}, std::pair{p.to, p.from}}) {
      EXPECT_EQ(d.energies(i, j), p.energy);
      EXPECT_EQ(d.distances(i, j), p.distance);
      EXPECT_EQ(d.lengths(i, j), p.length);
    }
  }
}

TEST(DistanceMatrix, TriangleInequalityHoldsInBothDirections) {
  const Collection c = Plates();
  DistanceMatrixOptions options;
  options.both_directions = true;
  const DistanceMatrix d = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  ASSERT_TRUE(d.converged);
  const int n = static_cast<int>(c.shapes.size());
  double smallest_slack = 1e300;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j)
      for (int k = 0; k < n; ++k) {
        if (i == j || j == k || i == k) continue;
        const double slack = d.distances(i, j) + d.distances(j, k) - d.distances(i, k);
        EXPECT_GT(slack, 0.0) << i << " -> " << j << " -> " << k;
        smallest_slack = std::min(smallest_slack, slack / d.distances(i, k));
      }
  // The test set is no degenerate case: no shape lies (nearly) on a geodesic between two others.
  EXPECT_GT(smallest_slack, 1e-3);
}

TEST(DistanceMatrix, ResultsDoNotDependOnTheNumberOfWorkers) {
  const Collection c = Plates();
  DistanceMatrixOptions options;
  options.both_directions = true;
  options.interpolation.fixed.mask = VertexMask(BoundaryVertices(c.topology, 0), c.topology.num_vertices);
  options.num_workers = 1;
  const DistanceMatrix one = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  options.num_workers = 2;
  const DistanceMatrix two = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  options.num_workers = 5;  // more workers than cores, fewer than pairs
  const DistanceMatrix five = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  EXPECT_EQ(one.num_workers, 1);
  EXPECT_EQ(two.num_workers, 2);
  EXPECT_EQ(five.num_workers, 5);
  for (const DistanceMatrix* other : {&two, &five}) {
    EXPECT_TRUE(one.energies == other->energies);
    EXPECT_TRUE(one.lengths == other->lengths);
    EXPECT_EQ(one.asymmetry, other->asymmetry);
    ASSERT_EQ(one.pairs.size(), other->pairs.size());
    for (size_t p = 0; p < one.pairs.size(); ++p) {
      EXPECT_EQ(one.pairs[p].iterations, other->pairs[p].iterations);
      EXPECT_EQ(one.pairs[p].el_residual, other->pairs[p].el_residual);
    }
  }
  // With the boundary fixed, each entry is still the independent interpolation's.
  for (const DistancePair& p : one.pairs) {
    InterpolationReport r;
    Interpolate(c.topology, c.shapes[p.from], c.shapes[p.to], options.num_steps, c.material, options.interpolation,
                &r);
    EXPECT_EQ(p.energy, r.path_energy) << p.from << " -> " << p.to;
    EXPECT_EQ(p.iterations, r.iterations);
  }
}

TEST(DistanceMatrix, BothDirectionsReportTheSmallAsymmetry) {
  const Collection c = Plates();
  DistanceMatrixOptions options;
  const DistanceMatrix one_way = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  options.both_directions = true;
  const DistanceMatrix d = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  const int n = static_cast<int>(c.shapes.size());
  ASSERT_EQ(d.pairs.size(), 12u);
  ASSERT_EQ(d.pair_asymmetry.rows(), n);
  double largest_difference = 0.0;
  for (int i = 0; i < n; ++i) {
    EXPECT_EQ(d.energies(i, i), 0.0);
    EXPECT_EQ(d.pair_asymmetry(i, i), 0.0);
    for (int j = 0; j < n; ++j) {
      if (i == j) continue;
      // The direction the default solves is the same solve.
      if (i < j) EXPECT_EQ(d.energies(i, j), one_way.energies(i, j));
      const double difference = std::abs(d.energies(i, j) - d.energies(j, i));
      largest_difference = std::max(largest_difference, difference);
      EXPECT_DOUBLE_EQ(d.pair_asymmetry(i, j), difference / std::max(d.energies(i, j), d.energies(j, i)));
      // W is not symmetric, so neither is E; for these moderate deformations, barely.
      EXPECT_GT(d.pair_asymmetry(i, j), 0.0);
      EXPECT_LT(d.pair_asymmetry(i, j), 0.1);
    }
  }
  EXPECT_DOUBLE_EQ(d.asymmetry, largest_difference / d.energies.maxCoeff());
  EXPECT_GT(d.asymmetry, 0.0);
}

TEST(DistanceMatrix, ProgressCountsThePairsAndEstimatesTheTimeLeft) {
  const Collection c = Plates();
  DistanceMatrixOptions options;
  options.num_steps = 2;
  options.num_workers = 2;
  std::vector<DistanceProgress> calls;
  options.progress = [&calls](const DistanceProgress& p) {
    ASSERT_NE(p.pair, nullptr);
    EXPECT_GT(p.pair->energy, 0.0);  // reported once solved
    calls.push_back(p);
  };
  const DistanceMatrix d = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  ASSERT_EQ(calls.size(), d.pairs.size());
  for (size_t k = 0; k < calls.size(); ++k) {
    EXPECT_EQ(calls[k].done, static_cast<int>(k) + 1);
    EXPECT_EQ(calls[k].total, 6);
    EXPECT_DOUBLE_EQ(calls[k].remaining, calls[k].elapsed * (6 - calls[k].done) / calls[k].done);
    if (k > 0) EXPECT_GE(calls[k].elapsed, calls[k - 1].elapsed);
  }
  EXPECT_EQ(calls.back().remaining, 0.0);
}

void ExpectOneLineError(const std::function<void()>& run, const std::string& part) {
  try {
    run();
    ADD_FAILURE() << "no error; expected one with '" << part << "'";
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find(part), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }
}

TEST(DistanceMatrix, CancellingAfterTwoPairsStopsBeforeTheNextAndThrows) {
  const Collection c = Plates();
  DistanceMatrixOptions options;
  options.num_workers = 1;
  std::atomic<int> finished{0};
  std::atomic<int> asked{0};
  options.progress = [&finished](const DistanceProgress&) { ++finished; };
  options.cancelled = [&finished, &asked] {
    ++asked;
    return finished >= 2;
  };
  try {
    ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
    FAIL() << "no Cancelled thrown";
  } catch (const Cancelled& e) {
    EXPECT_STREQ(e.what(), "distances: cancelled after 2 of 6 pairs");
  }
  EXPECT_EQ(finished, 2);
  EXPECT_GT(asked, 2);  // also inside the solves, not only between pairs

  // Two workers: the pair running when the cancel comes stops at its next iteration, so
  // at most one more pair finishes.
  finished = 0;
  options.num_workers = 2;
  EXPECT_THROW(ComputeDistanceMatrix(c.topology, c.shapes, c.material, options), Cancelled);
  EXPECT_GE(finished, 2);
  EXPECT_LE(finished, 3);

  // A cancel during the first pair's solve stops it there.
  finished = 0;
  options.num_workers = 1;
  options.cancelled = [&asked] { return ++asked > 3; };
  asked = 0;
  EXPECT_THROW(ComputeDistanceMatrix(c.topology, c.shapes, c.material, options), Cancelled);
  EXPECT_EQ(finished, 0);
}

TEST(DistanceMatrix, APredicateThatNeverCancelsChangesNoBit) {
  const Collection c = Plates();
  DistanceMatrixOptions options;
  options.num_workers = 2;
  const DistanceMatrix plain = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  options.cancelled = [] { return false; };
  const DistanceMatrix watched = ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
  EXPECT_TRUE(plain.energies == watched.energies);
  EXPECT_TRUE(plain.lengths == watched.lengths);
}

TEST(DistanceMatrix, AFailingProgressStopsTheRemainingPairs) {
  const Collection c = Plates();
  DistanceMatrixOptions options;
  options.num_workers = 1;
  int calls = 0;
  options.progress = [&calls](const DistanceProgress&) {
    ++calls;
    throw Error("stop here");
  };
  try {
    ComputeDistanceMatrix(c.topology, c.shapes, c.material, options);
    FAIL() << "no Error thrown";
  } catch (const Error& e) {
    EXPECT_STREQ(e.what(), "stop here");
  }
  EXPECT_EQ(calls, 1);
}

TEST(DistanceMatrix, BadInputIsAOneLineError) {
  const Collection c = Plates();
  auto run = [&c](const std::vector<Positions>& shapes, const DistanceMatrixOptions& options) {
    return [&c, shapes, options]() { ComputeDistanceMatrix(c.topology, shapes, c.material, options); };
  };
  const DistanceMatrixOptions defaults;
  ExpectOneLineError(run({c.shapes[0]}, defaults), "at least 2 shapes, got 1");
  ExpectOneLineError(run({}, defaults), "at least 2 shapes, got 0");
  const TriangleMesh other = MakePlate(5, 5);
  ExpectOneLineError(run({c.shapes[0], other.vertices}, defaults), "shape 1 has 36 vertices, the topology 49");
  Positions broken = c.shapes[1];
  broken(3, 1) = std::nan("");
  ExpectOneLineError(run({c.shapes[0], c.shapes[2], broken}, defaults), "shape 2 has non-finite coordinates");
  DistanceMatrixOptions options;
  options.num_steps = 0;
  ExpectOneLineError(run(c.shapes, options), "K must be >= 1, got 0");
  options = defaults;
  options.num_workers = -1;
  ExpectOneLineError(run(c.shapes, options), "num_workers must be >= 0");
  options = defaults;
  options.interpolation.num_threads = 0;
  ExpectOneLineError(run(c.shapes, options), "num_threads must be >= 1");
  options = defaults;
  options.interpolation.fixed.mask.assign(5, true);
  ExpectOneLineError(run(c.shapes, options), "distances: the fixed-vertex mask has 5 entries for 49 vertices");
  // What the per-pair solves reject comes back from the workers, as one error.
  options = defaults;
  options.num_workers = 2;
  options.interpolation.relative_tolerance = -1.0;
  ExpectOneLineError(run(c.shapes, options), "interpolation: tolerances must be >= 0");
}

}  // namespace
}  // namespace shellspace
