// shellspace/input_files.h
//
// What every file shellspace reads must be: meshes (mesh_io.h), vertex index files
// (vertex_selection.h), saved PGA models (pga_model_io.h), and in the CLI scenes, shape
// lists and output summaries. Each is a regular file (a symbolic link to one is fine),
// opened without blocking and no larger than MaxInputFileSize(). Anything else is a
// one-line shellspace::Error "<path>: <what it is>" before a byte is read: a missing
// file, a directory, a FIFO, a character device (/dev/zero, also through a symlink), a
// block device, a socket, a file without read permission, or one above the limit.
// Every read stops at the size the file had when it was opened, so a file that grows
// while it is read cannot make a read run on.
//
// The limit is process-wide, 1 GiB (kDefaultMaxInputFileSize) unless set; the CLI sets
// it from --max-input-size or the environment variable SHELLSPACE_MAX_INPUT_SIZE
// (docs/cli.md). Reading a mesh needs about as much memory as the mesh itself (24
// bytes per vertex and 12 per triangle) on top of a 1 MiB buffer, whatever the format.
#ifndef SHELLSPACE_INPUT_FILES_H_
#define SHELLSPACE_INPUT_FILES_H_

#include <cstdint>
#include <string>

namespace shellspace {

// The default of MaxInputFileSize(): 1 GiB.
inline constexpr std::uint64_t kDefaultMaxInputFileSize = std::uint64_t{1} << 30;

// The largest input file, in bytes, that the readers accept.
std::uint64_t MaxInputFileSize();
// Sets it (bytes, at least 1; throws shellspace::Error for 0). Safe to call from any
// thread; reads already open keep the limit they were opened with.
void SetMaxInputFileSize(std::uint64_t bytes);

// Parses a size for SetMaxInputFileSize: a positive integer number of bytes with an
// optional suffix K, M, G or T (powers of 1024, case-insensitive, an optional trailing
// "B" or "iB": "4096", "64K", "512MiB", "2G"). Throws shellspace::Error naming `text`.
std::uint64_t ParseByteSize(const std::string& text);

// Checks that `path` is a regular, readable file within the limit, as the readers do
// before reading it (opened and closed, nothing read). Throws the readers' Error.
void CheckInputFile(const std::string& path);

}  // namespace shellspace

#endif  // SHELLSPACE_INPUT_FILES_H_
