// libFuzzer target for the mesh readers: the input bytes become a file with the
// extension SHELLSPACE_FUZZ_EXTENSION (".obj" or ".ply"), read by ReadMesh and, if
// that succeeds, checked by Topology::FromFaces. Both may reject the input with
// shellspace::Error (that is the expected outcome for garbage); anything else (a
// crash, a sanitizer report, another exception, an allocation beyond libFuzzer's
// -rss_limit_mb) is a bug. Built by -DSHELLSPACE_FUZZ=ON with clang; run by
// scripts/fuzz.sh.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>

#include "shellspace/mesh_io.h"
#include "shellspace/topology.h"
#include "shellspace/types.h"

#ifndef SHELLSPACE_FUZZ_EXTENSION
#error "define SHELLSPACE_FUZZ_EXTENSION"
#endif

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // One file per process (libFuzzer runs inputs one after another in a process).
  static const std::string path =
      "/tmp/shellspace_fuzz_" + std::to_string(getpid()) + SHELLSPACE_FUZZ_EXTENSION;
  std::FILE* file = std::fopen(path.c_str(), "wb");
  if (file == nullptr) return 0;
  if (size > 0) std::fwrite(data, 1, size, file);
  std::fclose(file);
  try {
    const shellspace::MeshData mesh = shellspace::ReadMesh(path);
    (void)shellspace::Topology::FromFaces(mesh.faces, static_cast<int>(mesh.vertices.rows()));
  } catch (const shellspace::Error&) {
  }
  return 0;
}
