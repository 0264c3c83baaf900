#include "distributed/journal.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <utility>

#include "core/bytes.h"
#include "io/file_io.h"

namespace shellspace {
namespace distributed {
namespace {

const char kFirstLine[] = "shellspace journal 1\n";
constexpr size_t kFirstLineSize = sizeof(kFirstLine) - 1;
constexpr uint32_t kMagic = 0x4a4c5353;  // "SSLJ"
constexpr int kHeaderItem = -1;
constexpr size_t kFrameOverhead = 4 + 4 + 8 + 8;

uint64_t FrameChecksum(int32_t item, uint64_t length, const char* bytes) {
  uint64_t hash = internal::Fnv1a(&item, sizeof(item));
  hash = internal::Fnv1a(&length, sizeof(length), hash);
  return internal::Fnv1a(bytes, length, hash);
}

std::string Frame(int item, const std::string& bytes) {
  internal::ByteWriter out;
  out.Put<uint32_t>(kMagic).Put<int32_t>(item).Put<uint64_t>(bytes.size());
  std::string frame = out.Take() + bytes;
  const uint64_t checksum = FrameChecksum(item, bytes.size(), bytes.data());
  frame.append(reinterpret_cast<const char*>(&checksum), sizeof(checksum));
  return frame;
}

// The frame at `offset` of `text`, or false where none whole and intact starts there.
bool ReadFrame(const std::string& text, size_t offset, int* item, std::string* bytes, size_t* end) {
  if (text.size() - offset < kFrameOverhead) return false;
  const char* at = text.data() + offset;
  uint32_t magic;
  int32_t frame_item;
  uint64_t length, checksum;
  std::memcpy(&magic, at, 4);
  std::memcpy(&frame_item, at + 4, 4);
  std::memcpy(&length, at + 8, 8);
  if (magic != kMagic || length > text.size() - offset - kFrameOverhead) return false;
  std::memcpy(&checksum, at + 16 + length, 8);
  if (checksum != FrameChecksum(frame_item, length, at + 16)) return false;
  *item = frame_item;
  bytes->assign(at + 16, length);
  *end = offset + kFrameOverhead + length;
  return true;
}

std::string EncodeHeader(const JournalHeader& h) {
  internal::ByteWriter out;
  out.PutString(h.task).Put<int32_t>(h.total).Put(h.fingerprint.inputs).Put(h.fingerprint.settings);
  return out.Take();
}

JournalHeader DecodeHeader(const std::string& bytes, const std::string& path) {
  internal::ByteReader in(bytes, path);
  JournalHeader h;
  h.task = in.GetString();
  h.total = in.Get<int32_t>();
  h.fingerprint.inputs = in.Get<uint64_t>();
  h.fingerprint.settings = in.Get<uint64_t>();
  return h;
}

// "" where `found` is the journal of the run `wanted` describes, else how it differs.
std::string Difference(const JournalHeader& found, const JournalHeader& wanted) {
  if (found.task != wanted.task) return "it is a journal of `" + found.task + "`";
  if (found.fingerprint.inputs != wanted.fingerprint.inputs) return "its input shapes differ";
  if (found.total != wanted.total)
    return "it has " + std::to_string(found.total) + " items, this run " + std::to_string(wanted.total);
  if (found.fingerprint.settings != wanted.fingerprint.settings) return "its settings differ";
  return "";
}

int OpenForAppend(const std::string& path) {
  const int fd = open(path.c_str(), O_WRONLY | O_APPEND | O_CLOEXEC);
  if (fd < 0) throw internal::FileError(path, std::string("cannot open the journal (") + std::strerror(errno) + ")");
  return fd;
}

}  // namespace

Journal Journal::Create(const std::string& path, const JournalHeader& header) {
  internal::WriteTextFileAtomically(path, std::string(kFirstLine) + Frame(kHeaderItem, EncodeHeader(header)));
  return Journal(path, OpenForAppend(path));
}

Journal Journal::Resume(const std::string& path, const JournalHeader& header, std::map<int, std::string>* records,
                        long long* dropped_bytes) {
  const std::string text = internal::ReadInputFile(path);
  const std::string refused = path + ": not the journal of this run (";
  const std::string advice = "); remove it, or run without --resume to start over";
  int item = 0;
  std::string bytes;
  size_t offset = kFirstLineSize;
  if (text.compare(0, kFirstLineSize, kFirstLine) != 0 || !ReadFrame(text, offset, &item, &bytes, &offset) ||
      item != kHeaderItem)
    throw Error(refused + "not a shellspace journal, or its header is damaged" + advice);
  const std::string difference = Difference(DecodeHeader(bytes, path), header);
  if (!difference.empty()) throw Error(refused + difference + advice);
  records->clear();
  while (ReadFrame(text, offset, &item, &bytes, &offset)) {
    if (item < 0 || item >= header.total) break;  // an intact frame of no item here: damaged
    records->emplace(item, std::move(bytes));
  }
  *dropped_bytes = static_cast<long long>(text.size() - offset);
  if (*dropped_bytes > 0 && truncate(path.c_str(), static_cast<off_t>(offset)) != 0)
    throw internal::FileError(path, std::string("cannot drop the journal's damaged end (") + std::strerror(errno) + ")");
  return Journal(path, OpenForAppend(path));
}

Journal::Journal(Journal&& other) noexcept : path_(std::move(other.path_)), fd_(std::exchange(other.fd_, -1)) {}

Journal& Journal::operator=(Journal&& other) noexcept {
  if (this != &other) {
    if (fd_ >= 0) close(fd_);
    path_ = std::move(other.path_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

Journal::~Journal() {
  if (fd_ >= 0) close(fd_);
}

void Journal::Append(int item, const std::string& record) { Write(item, record); }

void Journal::Write(int item, const std::string& bytes) {
  const std::string frame = Frame(item, bytes);
  size_t written = 0;
  while (written < frame.size()) {
    const ssize_t n = write(fd_, frame.data() + written, frame.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw internal::FileError(path_, std::string("cannot write the journal (") + std::strerror(errno) + ")");
    written += static_cast<size_t>(n);
  }
  if (fdatasync(fd_) != 0)
    throw internal::FileError(path_, std::string("cannot flush the journal to disk (") + std::strerror(errno) + ")");
}

}  // namespace distributed
}  // namespace shellspace
