// Internal: a run's journal (docs/scaling.md), the file in --out DIR to which a
// collection command appends every finished item's record, so that `--resume`
// continues a run that was killed without recomputing those items.
//
// Format (the machine's byte order): the line "shellspace journal 1\n", then frames
// of [u32 magic][i32 item][u64 length][length bytes][u64 FNV-1a of item, length and
// the bytes]. The first frame (item -1) is the header: the task, the number of items
// and the ItemFingerprint (hashes of the inputs and of the settings) of the run that
// wrote it; the others are items' records. Each frame is appended whole and flushed
// to disk (fdatasync) before its item counts as done, so a crash (even
// SIGKILL, or power loss) leaves whole frames followed at worst by a torn one; a frame
// whose magic, length or checksum is wrong ends the journal: it and everything after
// it are dropped (truncated) when the journal is reopened, and those items are
// computed again. Cost: one write and one fdatasync per item.
#ifndef SHELLSPACE_SRC_DISTRIBUTED_JOURNAL_H_
#define SHELLSPACE_SRC_DISTRIBUTED_JOURNAL_H_

#include <map>
#include <string>

#include "shellspace/item_source.h"

namespace shellspace {
namespace distributed {

struct JournalHeader {
  std::string task;  // "distances", "pga"
  int total = 0;     // the run's items
  ItemFingerprint fingerprint;
};

class Journal {
 public:
  // Starts a new journal at `path` (replacing any file there: written beside it and
  // renamed, so an old journal stays whole until the new one has its header).
  static Journal Create(const std::string& path, const JournalHeader& header);
  // Reopens the journal at `path` to continue its run: *records gets every whole
  // record (item -> bytes; the first of an item if it appears twice), a damaged tail is
  // truncated (*dropped_bytes: its size). Throws a one-line shellspace::Error where
  // `path` is not a journal, or one of another task, item count, inputs or settings
  // than `header`.
  static Journal Resume(const std::string& path, const JournalHeader& header, std::map<int, std::string>* records,
                        long long* dropped_bytes);

  Journal(Journal&& other) noexcept;
  Journal& operator=(Journal&& other) noexcept;
  Journal(const Journal&) = delete;
  Journal& operator=(const Journal&) = delete;
  ~Journal();

  // Appends item `item`'s record and flushes it to disk (throws Error if it cannot).
  void Append(int item, const std::string& record);
  const std::string& path() const { return path_; }

 private:
  Journal(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}
  void Write(int item, const std::string& bytes);
  std::string path_;
  int fd_ = -1;
};

}  // namespace distributed
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_DISTRIBUTED_JOURNAL_H_
