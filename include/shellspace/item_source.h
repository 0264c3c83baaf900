// shellspace/item_source.h
//
// Where the independent items of a collection computation come from and where their
// results go: the pairs of a distance matrix (DistanceMatrixOptions::items,
// distances.h) and the logarithms of PGA (PgaOptions::items, pga.h). Without a source
// (nullptr) every item is computed in the calling process, handed to its workers in
// index order as they become free. A source can instead spread the items over several
// processes (the tool's MPI runs, docs/scaling.md), skip items finished by an earlier
// run (a journal) and record each as it finishes.
//
// The computation calls Begin once, then, from each of its workers (concurrently),
// Next until it returns kNone, computing each item it gets and passing its result to
// Finished as a record (bytes in the computation's own encoding, opaque to the
// source); once its workers have all returned (also after a failure or a
// cancellation), it calls Close once and builds its result from the records. An item's
// record does not depend on the process or worker that computed it or on when, only
// on the item (each is computed with the computation's per-item thread count), so the
// result is the same whatever the source does.
#ifndef SHELLSPACE_ITEM_SOURCE_H_
#define SHELLSPACE_ITEM_SOURCE_H_

#include <cstdint>
#include <string>
#include <vector>

namespace shellspace {

// What identifies a computation's items: hashes of the inputs that define them (the
// shapes' positions, the base point, warm starts, fixed vertices) and of the
// settings that change their results (K, material, solver options, per-item threads;
// not the number of workers). Equal hashes: the same items with the same results.
struct ItemFingerprint {
  uint64_t inputs = 0;
  uint64_t settings = 0;
};

// How an item went, for progress and for listing failures.
struct ItemOutcome {
  bool converged = true;
  double residual = 0.0;  // the solve's final residual (EL residual of a geodesic)
  std::string detail;     // one line, e.g. "3 -> 7, E 0.0123, 5 iterations"
};

class ItemSource {
 public:
  static constexpr int kNone = -1;
  virtual ~ItemSource() = default;
  // Before any other call: `total` items, identified by `fingerprint`. May throw
  // shellspace::Error (e.g. a journal of other items); the computation then throws it.
  virtual void Begin(int total, const ItemFingerprint& fingerprint) = 0;
  // The next item for the calling worker to compute, or kNone: no more for it (all
  // handed out, or the run stops). Thread-safe.
  virtual int Next() = 0;
  // The calling worker computed `item`. Thread-safe.
  virtual void Finished(int item, std::string record, const ItemOutcome& outcome) = 0;
  // After every worker returned. `failure`: "" or the message of what stopped this
  // process's workers (an exception from an item, which the computation rethrows, or
  // the cancellation: then `cancelled`).
  // Returns true, with records->at(i) item i's record for every i, where this process
  // builds the result; false where another process does (the computation then returns
  // an empty result). Throws Cancelled where items are missing because the run was
  // stopped, Error where another process failed.
  virtual bool Close(const std::string& failure, bool cancelled, std::vector<std::string>* records) = 0;
};

}  // namespace shellspace

#endif  // SHELLSPACE_ITEM_SOURCE_H_
