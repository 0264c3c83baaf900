// Internal: the one format of file errors, the one checked opener every input of
// shellspace goes through (shellspace/input_files.h says what it refuses), and the one
// atomic file writer every output goes through (meshes, path shapes, summaries, scenes).
#ifndef SHELLSPACE_SRC_FILE_IO_H_
#define SHELLSPACE_SRC_FILE_IO_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <ostream>
#include <string>

#include "shellspace/types.h"

namespace shellspace {
namespace internal {

// The error for a problem with file `path`: Error("<path>: <message>").
Error FileError(const std::string& path, const std::string& message);

// A regular file open for reading, checked as shellspace/input_files.h says: not
// blocking on open, refused (FileError naming the path and what it is) unless it is a
// regular file within MaxInputFileSize(). Reads never go beyond size().
class InputFile {
 public:
  explicit InputFile(const std::string& path);
  ~InputFile();
  InputFile(const InputFile&) = delete;
  InputFile& operator=(const InputFile&) = delete;

  const std::string& path() const { return path_; }
  // The size when it was opened.
  std::uint64_t size() const { return size_; }
  // Reads up to `n` bytes at the current offset, never past size(); 0 at the end.
  // Throws FileError on a read error.
  std::size_t Read(char* buffer, std::size_t n);
  // Back to the start of the file.
  void Rewind();
  // The bytes from the current offset up to size() (fewer if the file shrank).
  std::string ReadRest();

 private:
  std::string path_;
  int fd_ = -1;
  std::uint64_t size_ = 0;
  std::uint64_t offset_ = 0;
};

// The contents of input file `path`. With `allow_standard_input`, "-" is standard
// input instead, read up to MaxInputFileSize() bytes (more is an error naming
// "standard input").
std::string ReadInputFile(const std::string& path, bool allow_standard_input = false);

// The message of `error` without its leading "<path>: ", for callers that put the
// file's role in front ("LIST: cannot read the shape list (REASON)").
std::string ReasonOf(const Error& error, const std::string& path);

// Writes `path` atomically: `write` fills a temporary file in the target's folder
// (rename is atomic only within a file system) whose name no other process or
// concurrent call uses, which is then renamed into place; a failed write leaves
// neither a half-written target nor the temporary. `write` returns false on failure.
// Throws Error (without the path: callers wrap it with FileError) if the folder is
// missing or the file cannot be written or moved into place.
void WriteFileAtomically(const std::string& path, const std::function<bool(std::ostream&)>& write);

// WriteFileAtomically for text; throws FileError(path, ...).
void WriteTextFileAtomically(const std::string& path, const std::string& text);

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_FILE_IO_H_
