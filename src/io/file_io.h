// Internal: the one format of file errors, and the one atomic file writer every
// output of shellspace goes through (meshes, path shapes, summaries, scenes).
#ifndef SHELLSPACE_SRC_FILE_IO_H_
#define SHELLSPACE_SRC_FILE_IO_H_

#include <functional>
#include <ostream>
#include <string>

#include "shellspace/types.h"

namespace shellspace {
namespace internal {

// The error for a problem with file `path`: Error("<path>: <message>").
Error FileError(const std::string& path, const std::string& message);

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
