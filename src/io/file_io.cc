#include "io/file_io.h"

#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <system_error>
#include <utility>

namespace shellspace {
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

}  // namespace

Error FileError(const std::string& path, const std::string& message) { return Error(path + ": " + message); }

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
