#include "io/file_io.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cctype>
#include <cerrno>
#include <climits>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <utility>

#include "shellspace/input_files.h"

namespace shellspace {

namespace {

std::atomic<std::uint64_t> max_input_file_size{kDefaultMaxInputFileSize};

}  // namespace

std::uint64_t MaxInputFileSize() { return max_input_file_size.load(); }

void SetMaxInputFileSize(std::uint64_t bytes) {
  if (bytes == 0) throw Error("the input file size limit must be at least 1 byte");
  max_input_file_size.store(bytes);
}

std::uint64_t ParseByteSize(const std::string& text) {
  const auto fail = [&text]() -> std::uint64_t {
    throw Error("'" + text + "' is not a size (bytes, or a number with K, M, G or T: 4096, 64K, 512M, 2G)");
  };
  std::size_t digits = 0;
  while (digits < text.size() && std::isdigit(static_cast<unsigned char>(text[digits]))) ++digits;
  if (digits == 0 || digits > 15) return fail();
  std::uint64_t value = std::stoull(text.substr(0, digits));
  std::string suffix = text.substr(digits);
  for (char& c : suffix) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  if (suffix.size() > 1 && (suffix.substr(1) == "B" || suffix.substr(1) == "IB")) suffix.resize(1);
  int shift = 0;
  if (suffix == "K") shift = 10;
  else if (suffix == "M") shift = 20;
  else if (suffix == "G") shift = 30;
  else if (suffix == "T") shift = 40;
  else if (!suffix.empty() && suffix != "B") return fail();
  if (value == 0 || value > (std::uint64_t{1} << (63 - shift))) return fail();
  return value << shift;
}

void CheckInputFile(const std::string& path) { internal::InputFile file(path); }

namespace internal {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const std::string& message) { throw Error(message); }

// Removes the temporary file unless it was renamed into place.
class TemporaryFile {
 public:
  explicit TemporaryFile(fs::path path) : path_(std::move(path)) {}
  ~TemporaryFile() {
    std::error_code ignored;
    if (!committed_) fs::remove(path_, ignored);
  }
  TemporaryFile(const TemporaryFile&) = delete;
  TemporaryFile& operator=(const TemporaryFile&) = delete;

  const fs::path& path() const { return path_; }
  void Commit() { committed_ = true; }

 private:
  fs::path path_;
  bool committed_ = false;
};

// A name in the target's folder that no other process or concurrent call uses.
fs::path TemporaryName(const fs::path& target) {
  static std::atomic<unsigned> counter{0};
  fs::path name = target;
  name.replace_filename("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                        std::to_string(counter++));
  return name;
}

// What a file of mode `mode` is, for "<path>: is a FIFO (named pipe), not a regular file"
// ("" for a kind without a name).
std::string FileKind(mode_t mode) {
  if (S_ISDIR(mode)) return "a directory";
  if (S_ISFIFO(mode)) return "a FIFO (named pipe)";
  if (S_ISCHR(mode)) return "a character device";
  if (S_ISBLK(mode)) return "a block device";
  if (S_ISSOCK(mode)) return "a socket";
  return "";
}

// " (a symbolic link to TARGET)" when `path` is a link, else "".
std::string LinkNote(const std::string& path) {
  struct stat link;
  if (::lstat(path.c_str(), &link) != 0 || !S_ISLNK(link.st_mode)) return "";
  char* resolved = ::realpath(path.c_str(), nullptr);
  if (resolved == nullptr) return " (a symbolic link)";
  const std::string target(resolved);
  std::free(resolved);
  return " (a symbolic link to " + target + ")";
}

[[noreturn]] void FailKind(const std::string& path, mode_t mode) {
  const std::string kind = FileKind(mode);
  throw FileError(path, "is " + (kind.empty() ? "" : kind + ", ") + "not a regular file" + LinkNote(path));
}

// The message for a failed stat or open of `path` (errno `error`).
std::string OpenErrorMessage(const std::string& path, int error) {
  if (error == ENOENT) {
    struct stat link;
    if (::lstat(path.c_str(), &link) == 0 && S_ISLNK(link.st_mode)) return "does not exist (a broken symbolic link)";
    return "file does not exist";
  }
  if (error == EACCES) return "cannot be read (permission denied)";
  return std::string("cannot be opened (") + std::strerror(error) + ")";
}

std::string SizeText(std::uint64_t bytes) {
  std::string text = std::to_string(bytes) + " bytes";
  const char* units[] = {"KiB", "MiB", "GiB", "TiB"};
  int unit = -1;
  double value = static_cast<double>(bytes);
  while (value >= 1024 && unit < 3) value /= 1024, ++unit;
  if (unit >= 0) {
    char shown[32];
    std::snprintf(shown, sizeof(shown), " (%.3g %s)", value, units[unit]);
    text += shown;
  }
  return text;
}

}  // namespace

InputFile::InputFile(const std::string& path) : path_(path) {
  // stat first, so that a FIFO or a device is refused without being opened at all
  // (opening some devices has effects); fstat again after opening, for a file that
  // was replaced in between.
  struct stat info;
  if (::stat(path.c_str(), &info) != 0) throw FileError(path, OpenErrorMessage(path, errno));
  if (!S_ISREG(info.st_mode)) FailKind(path, info.st_mode);
  // O_NONBLOCK: should the path have become a FIFO since, open must not wait for a writer.
  fd_ = ::open(path.c_str(), O_RDONLY | O_NONBLOCK | O_CLOEXEC | O_NOCTTY);
  if (fd_ < 0) throw FileError(path, OpenErrorMessage(path, errno));
  if (::fstat(fd_, &info) != 0 || !S_ISREG(info.st_mode)) {
    const int error = errno;
    ::close(fd_);
    if (S_ISREG(info.st_mode)) throw FileError(path, OpenErrorMessage(path, error));
    FailKind(path, info.st_mode);
  }
  size_ = static_cast<std::uint64_t>(info.st_size);
  const std::uint64_t limit = MaxInputFileSize();
  if (size_ > limit) {
    ::close(fd_);
    throw FileError(path, "is " + SizeText(size_) + ", larger than the input file limit of " + SizeText(limit) +
                              " (shellspace --max-input-size, SHELLSPACE_MAX_INPUT_SIZE, SetMaxInputFileSize)");
  }
}

InputFile::~InputFile() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t InputFile::Read(char* buffer, std::size_t n) {
  const std::uint64_t left = size_ - std::min(offset_, size_);
  n = static_cast<std::size_t>(std::min<std::uint64_t>(n, left));
  std::size_t done = 0;
  while (done < n) {
    const ssize_t got = ::read(fd_, buffer + done, n - done);
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw FileError(path_, std::string("read error (") + std::strerror(errno) + ")");
    if (got == 0) break;  // the file shrank since it was opened
    done += static_cast<std::size_t>(got);
  }
  offset_ += done;
  return done;
}

void InputFile::Rewind() {
  if (::lseek(fd_, 0, SEEK_SET) != 0) throw FileError(path_, std::string("cannot seek (") + std::strerror(errno) + ")");
  offset_ = 0;
}

std::string InputFile::ReadRest() {
  std::string data(static_cast<std::size_t>(size_ - std::min(offset_, size_)), '\0');
  data.resize(Read(data.data(), data.size()));
  return data;
}

std::string ReadInputFile(const std::string& path, bool allow_standard_input) {
  if (!allow_standard_input || path != "-") return InputFile(path).ReadRest();
  const std::uint64_t limit = MaxInputFileSize();
  std::string data;
  char chunk[1 << 16];
  for (;;) {
    const ssize_t got = ::read(STDIN_FILENO, chunk, sizeof(chunk));
    if (got < 0 && errno == EINTR) continue;
    if (got < 0) throw FileError("standard input", std::string("read error (") + std::strerror(errno) + ")");
    if (got == 0) return data;
    if (data.size() + static_cast<std::uint64_t>(got) > limit)
      throw FileError("standard input", "more than the input file limit of " + SizeText(limit));
    data.append(chunk, static_cast<std::size_t>(got));
  }
}

Error FileError(const std::string& path, const std::string& message) { return Error(path + ": " + message); }

std::string ReasonOf(const Error& error, const std::string& path) {
  const std::string message = error.what();
  return message.rfind(path + ": ", 0) == 0 ? message.substr(path.size() + 2) : message;
}

void WriteFileAtomically(const std::string& path, const std::function<bool(std::ostream&)>& write) {
  const fs::path target(path);
  const fs::path folder = target.has_parent_path() ? target.parent_path() : fs::path(".");
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) Fail("folder '" + folder.string() + "' does not exist");
  if (target.filename().empty()) Fail("no file name");

  TemporaryFile temporary(TemporaryName(target));
  {
    std::ofstream out(temporary.path(), std::ios::binary | std::ios::trunc);
    if (!out) {
      Fail("cannot create a temporary file in '" + folder.string() + "' (" + std::strerror(errno) + ")");
    }
    bool ok = false;
    try {
      ok = write(out);
    } catch (const std::exception& e) {
      Fail(std::string("writing failed (") + e.what() + ")");
    }
    out.flush();
    if (!ok || !out) Fail("writing failed (disk full or I/O error?)");
    out.close();
    if (out.fail()) Fail("writing failed when closing the file");
  }
  fs::rename(temporary.path(), target, ec);
  if (ec) Fail("cannot move the written file into place (" + ec.message() + ")");
  temporary.Commit();
}

void WriteTextFileAtomically(const std::string& path, const std::string& text) {
  try {
    WriteFileAtomically(path, [&](std::ostream& out) { return static_cast<bool>(out << text); });
  } catch (const Error& e) {
    throw FileError(path, e.what());
  }
}

}  // namespace internal
}  // namespace shellspace
