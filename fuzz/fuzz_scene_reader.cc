// libFuzzer target for the scene reader (apps/commands/scene.h, docs/scenes.md): the
// input bytes are the text of a scene file, parsed by ParseScene and checked by
// CheckScene (the task, then every key of that task through its ReadScene and
// Finish, as `shellspace run --check` does). Both may reject the input with
// shellspace::Error (the expected outcome for garbage); anything else (a crash, a
// sanitizer report, another exception such as nlohmann::json's type_error, a huge
// allocation) is a bug.
//
// Nothing is computed and no file is read: checking a scene only resolves file names
// and tests that the shape files exist. Relative names resolve against a sandbox
// folder made once per process, /tmp/shellspace_fuzz_scene_PID/scenes, next to empty
// stand-ins for the meshes the shipped scenes name (../plate.obj, ...), so seeds taken
// from data/scenes/ get past the shapes check and the fuzzer reaches the other keys.
// Built by -DSHELLSPACE_FUZZ=ON with clang; run by scripts/fuzz.sh.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "commands/scene.h"
#include "shellspace/types.h"

namespace {

std::string MakeSandbox() {
  const std::filesystem::path root = "/tmp/shellspace_fuzz_scene_" + std::to_string(getpid());
  std::filesystem::create_directories(root / "scenes");
  for (const char* name : {"plate.obj", "plate_bent.obj", "plate_bump.obj", "plate_rolled.obj", "hexagon.obj",
                           "hexagon_bump.obj", "scenes/a.obj", "scenes/b.obj", "scenes/c.obj", "scenes/d.obj",
                           "scenes/fixed.txt"})
    std::ofstream(root / name).flush();
  return (root / "scenes").string();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const std::string sandbox = MakeSandbox();
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    shellspace::cli::SceneReader scene = shellspace::cli::ParseScene(text, "fuzz.json", sandbox);
    shellspace::cli::CheckScene(scene);
  } catch (const shellspace::Error&) {
  }
  return 0;
}
