// Hostile input paths end to end: a FIFO, a symlink to /dev/zero, a folder, a file
// without read permission and an over-limit file given as a mesh, a vertex index file
// (--fixed, a scene's fixed.files), a scene or a shape list (--list) end in exit code 1
// and one error line naming the path and what it is, before anything is computed;
// `run --check` finds the same. A FIFO must never block: ctest's TIMEOUT on this test
// turns a hang into a failure.
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "test_util.h"

namespace shellspace {
namespace {

using testing::RunTool;
using testing::ToolRun;

namespace fs = std::filesystem;

int CountLines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

// Exit code 1 and one line on stderr containing `words` (and `path`, if given).
void ExpectOneLineError(const ToolRun& run, const std::string& words, const std::string& what,
                        const std::string& path = "") {
  EXPECT_EQ(run.exit_code, 1) << what << ": " << run.err;
  EXPECT_NE(run.err.find(path), std::string::npos) << what << ": " << run.err;
  EXPECT_EQ(CountLines(run.err), 1) << what << ": " << run.err;
  EXPECT_NE(run.err.find(words), std::string::npos) << what << ": " << run.err;
  EXPECT_EQ(run.err.find("internal error"), std::string::npos) << what << ": " << run.err;
}

std::string WriteFile(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

// A folder with one hostile file, named `name`, made by `make`.
class HostilePathTest : public ::testing::Test {
 protected:
  const std::string dir_ = testing::TempDir();
  const std::string a_ = testing::DataPath("hexagon.obj");
  const std::string b_ = testing::DataPath("hexagon_bump.obj");

  // Every command that reads `path` in the role it is made for (mesh, index file,
  // list, scene), each one error line naming the path, with `words`.
  void ExpectEveryCommandRefuses(const std::string& path, const std::string& words) {
    ExpectOneLineError(RunTool("energy " + a_ + " " + path), words, "energy", path);
    ExpectOneLineError(RunTool("interpolate " + path + " " + b_ + " --steps 2 --quiet"), words, "interpolate", path);
    ExpectOneLineError(RunTool("interpolate " + a_ + " " + b_ + " --steps 2 --quiet --fixed " + path), words,
                       "interpolate --fixed", path);
    ExpectOneLineError(RunTool("mean --list " + path + " --quiet"), words, "mean --list", path);
    const std::string list = WriteFile(dir_ + "/list.txt", a_ + "\n" + path + "\n");
    ExpectOneLineError(RunTool("mean --list " + list + " --quiet"), words, "mean --list naming it", path);
    ExpectOneLineError(RunTool("run " + path), words, "run (as the scene)", path);

    const std::string mesh_scene = WriteFile(
        dir_ + "/mesh_scene.json", R"({"task": "energy", "shapes": [")" + a_ + R"(", ")" + path + R"("]})");
    ExpectOneLineError(RunTool("run " + mesh_scene), words, "run", path);
    ExpectOneLineError(RunTool("run --check " + mesh_scene), words, "run --check", path);
    const std::string fixed_scene =
        WriteFile(dir_ + "/fixed_scene.json", R"({"task": "interpolate", "shapes": [")" + a_ + R"(", ")" + b_ +
                                                   R"("], "steps": 2, "fixed": {"files": [")" + path + R"("]}})");
    ExpectOneLineError(RunTool("run --check " + fixed_scene), words, "run --check (fixed.files)", path);
    ExpectOneLineError(RunTool("run " + fixed_scene + " --quiet"), words, "run (fixed.files)", path);
    const std::string list_scene = WriteFile(dir_ + "/list_scene.json", R"({"task": "mean", "list": ")" + list + R"("})");
    ExpectOneLineError(RunTool("run --check " + list_scene), words, "run --check (list naming it)", path);
  }
};

TEST_F(HostilePathTest, Fifo) {
  const std::string path = dir_ + "/fifo.obj";
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  ExpectEveryCommandRefuses(path, "is a FIFO (named pipe), not a regular file");
}

TEST_F(HostilePathTest, SymlinkToDevZero) {
  const std::string path = dir_ + "/x.obj";
  fs::create_symlink("/dev/zero", path);
  ExpectEveryCommandRefuses(path, "is a character device, not a regular file (a symbolic link to /dev/zero)");
}

TEST_F(HostilePathTest, Directory) {
  const std::string path = dir_ + "/x.obj";
  fs::create_directory(path);
  ExpectEveryCommandRefuses(path, "is a directory, not a regular file");
}

TEST_F(HostilePathTest, NoReadPermission) {
  if (geteuid() == 0) GTEST_SKIP() << "runs as root, which may read any file: nothing to refuse";
  const std::string path = dir_ + "/secret.obj";
  fs::copy_file(b_, path);
  ASSERT_EQ(chmod(path.c_str(), 0200), 0);
  ExpectEveryCommandRefuses(path, "cannot be read (permission denied)");
}

TEST_F(HostilePathTest, OverTheLimit) {
  const std::uintmax_t size = fs::file_size(b_);
  const std::string limit = std::to_string(size - 1);
  const std::string words = "larger than the input file limit of " + limit + " bytes";
  ExpectOneLineError(RunTool("energy " + a_ + " " + b_ + " --max-input-size " + limit), words, "--max-input-size");
  ExpectOneLineError(RunTool("--max-input-size " + limit + " energy " + a_ + " " + b_), words,
                     "--max-input-size before the command");
  ExpectOneLineError(testing::RunProgram("env", "SHELLSPACE_MAX_INPUT_SIZE=" + limit + " " SHELLSPACE_TOOL " energy " +
                                                    a_ + " " + b_),
                     words, "SHELLSPACE_MAX_INPUT_SIZE");
  const std::string scene =
      WriteFile(dir_ + "/scene.json", R"({"task": "energy", "shapes": [")" + a_ + R"(", ")" + b_ + R"("]})");
  ExpectOneLineError(RunTool("run --check " + scene + " --max-input-size " + limit), words, "run --check");
  // At the limit, and the flag over the environment.
  const std::string at = std::to_string(std::max(size, fs::file_size(a_)));
  EXPECT_EQ(RunTool("energy " + a_ + " " + b_ + " --max-input-size " + at).exit_code, 0);
  EXPECT_EQ(testing::RunProgram("env", "SHELLSPACE_MAX_INPUT_SIZE=10 " SHELLSPACE_TOOL " energy " + a_ + " " + b_ +
                                           " --max-input-size " + at)
                .exit_code,
            0);
  const ToolRun bad = RunTool("energy " + a_ + " " + b_ + " --max-input-size 12X");
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_NE(bad.err.find("'12X' is not a size"), std::string::npos) << bad.err;
}

TEST_F(HostilePathTest, ScenesAndListsFromStandardInput) {
  const std::string scene =
      WriteFile(dir_ + "/scene.json", R"({"task": "energy", "shapes": [")" + a_ + R"(", ")" + b_ + R"("]})");
  const ToolRun checked = RunTool("run --check - < " + scene);
  EXPECT_EQ(checked.exit_code, 0) << checked.err;
  EXPECT_NE(checked.out.find("a valid energy scene"), std::string::npos) << checked.out;
  const std::string list = WriteFile(dir_ + "/list.txt", a_ + "\n" + dir_ + "/absent.obj\n");
  const ToolRun listed = RunTool("mean --list - --quiet < " + list);
  ExpectOneLineError(listed, "standard input:2: " + dir_ + "/absent.obj: file does not exist", "mean --list -");
}

// Running out of memory (here: 100001 shapes of a geodesic under a 1 GB address space)
// is the documented one-line error and exit code 1, not "internal error: std::bad_alloc".
TEST(CliMemory, OutOfMemoryIsTheDocumentedError) {
#ifdef __SANITIZE_ADDRESS__  // (scripts/sanitize.sh)
  GTEST_SKIP() << "AddressSanitizer's shadow memory needs more address space than the cap leaves";
#endif
  const ToolRun run = testing::RunProgram(
      "sh", "-c 'ulimit -v 1000000 && exec " SHELLSPACE_TOOL " interpolate " + testing::DataPath("hexagon.obj") + " " +
                testing::DataPath("hexagon_bump.obj") + " --steps 100000 --quiet'");
  ExpectOneLineError(run, "shellspace: error: out of memory", "interpolate --steps 100000 in 1 GB");
}

}  // namespace
}  // namespace shellspace
