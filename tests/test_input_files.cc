// Tests of the checked opener every reader goes through (shellspace/input_files.h):
// FIFOs, devices, directories, unreadable and over-limit files are one-line errors
// naming the path before anything is read, and of what the streaming mesh reader
// promises beyond test_mesh_io (unused vertices, forward references, long tokens).
// The FIFO cases must return at once; ctest's TIMEOUT on this test catches a hang.
#include <gtest/gtest.h>
#include <malloc.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "shellspace/input_files.h"
#include "shellspace/mesh_io.h"
#include "shellspace/shape.h"
#include "shellspace/vertex_selection.h"
#include "test_util.h"

namespace shellspace {
namespace {

namespace fs = std::filesystem;

const char kTriangleObj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";

using testing::ErrorOf;

// One line, starting with the path, containing `words`.
void ExpectFileError(const std::string& message, const std::string& path, const std::string& words) {
  EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
  EXPECT_NE(message.find(words), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
}

// Every reader of a file, on `path`: each must fail with `words`.
void ExpectEveryReaderRefuses(const std::string& path, const std::string& words) {
  ExpectFileError(ErrorOf([&] { CheckInputFile(path); }), path, words);
  ExpectFileError(ErrorOf([&] { ReadMesh(path); }), path, words);
  ExpectFileError(ErrorOf([&] { LoadShape(path); }), path, words);
  ExpectFileError(ErrorOf([&] { ReadVertexIndexFile(path, 3); }), path, words);
}

std::string WriteFile(const std::string& path, const std::string& bytes) {
  std::ofstream(path, std::ios::binary) << bytes;
  return path;
}

// Restores the process-wide limit a test changes.
class LimitGuard {
 public:
  LimitGuard() : saved_(MaxInputFileSize()) {}
  ~LimitGuard() { SetMaxInputFileSize(saved_); }

 private:
  std::uint64_t saved_;
};

TEST(InputFiles, RefusesAFifoWithoutBlocking) {
  const std::string path = testing::TempDir() + "/fifo.obj";
  ASSERT_EQ(mkfifo(path.c_str(), 0600), 0);
  ExpectEveryReaderRefuses(path, "is a FIFO (named pipe), not a regular file");
}

TEST(InputFiles, RefusesASymlinkToDevZero) {
  const std::string path = testing::TempDir() + "/x.obj";
  fs::create_symlink("/dev/zero", path);
  ExpectEveryReaderRefuses(path, "is a character device, not a regular file (a symbolic link to /dev/zero)");
}

TEST(InputFiles, RefusesADirectory) {
  const std::string path = testing::TempDir() + "/x.obj";
  fs::create_directory(path);
  ExpectEveryReaderRefuses(path, "is a directory, not a regular file");
}

TEST(InputFiles, RefusesASocket) {
  const std::string path = testing::TempDir() + "/socket.obj";
  const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  ASSERT_LT(path.size(), sizeof(address.sun_path));
  std::strcpy(address.sun_path, path.c_str());
  ASSERT_EQ(bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)), 0);
  ExpectEveryReaderRefuses(path, "is a socket, not a regular file");
  close(fd);
}

TEST(InputFiles, RefusesMissingFilesAndBrokenLinks) {
  const std::string dir = testing::TempDir();
  ExpectEveryReaderRefuses(dir + "/absent.obj", "file does not exist");
  fs::create_symlink(dir + "/absent.obj", dir + "/link.obj");
  ExpectEveryReaderRefuses(dir + "/link.obj", "does not exist (a broken symbolic link)");
}

TEST(InputFiles, RefusesAFileWithoutReadPermission) {
  if (geteuid() == 0) GTEST_SKIP() << "runs as root, which may read any file: nothing to refuse";
  const std::string path = WriteFile(testing::TempDir() + "/secret.obj", kTriangleObj);
  ASSERT_EQ(chmod(path.c_str(), 0200), 0);
  ExpectEveryReaderRefuses(path, "cannot be read (permission denied)");
}

TEST(InputFiles, RefusesFilesAboveTheLimitAndReadsThoseAtIt) {
  LimitGuard guard;
  const std::string path = WriteFile(testing::TempDir() + "/x.obj", kTriangleObj);
  const std::uint64_t size = sizeof(kTriangleObj) - 1;
  SetMaxInputFileSize(size);
  EXPECT_EQ(ReadMesh(path).faces.rows(), 1);
  SetMaxInputFileSize(size - 1);
  ExpectEveryReaderRefuses(path, "is 32 bytes, larger than the input file limit of 31 bytes");
  EXPECT_NE(ErrorOf([] { SetMaxInputFileSize(0); }).find("at least 1 byte"), std::string::npos);
}

TEST(InputFiles, DefaultLimitIsOneGibibyte) {
  EXPECT_EQ(kDefaultMaxInputFileSize, std::uint64_t{1} << 30);
  EXPECT_EQ(MaxInputFileSize(), kDefaultMaxInputFileSize);
}

TEST(InputFiles, ParsesSizes) {
  EXPECT_EQ(ParseByteSize("4096"), 4096u);
  EXPECT_EQ(ParseByteSize("64K"), 65536u);
  EXPECT_EQ(ParseByteSize("64kb"), 65536u);
  EXPECT_EQ(ParseByteSize("512MiB"), 512u << 20);
  EXPECT_EQ(ParseByteSize("2G"), std::uint64_t{2} << 30);
  EXPECT_EQ(ParseByteSize("3T"), std::uint64_t{3} << 40);
  EXPECT_EQ(ParseByteSize("7B"), 7u);
  for (const char* bad : {"", "0", "0K", "-5", "1.5G", "12X", "K", "G12", "99999999999999999999"}) {
    EXPECT_NE(ErrorOf([bad] { ParseByteSize(bad); }).find("is not a size"), std::string::npos) << bad;
  }
}

// ---------------------------------------------------------------------------
// The streaming reader.

TEST(StreamingReader, LoadShapeRefusesUnusedVerticesThatReadMeshKeeps) {
  const std::string path = WriteFile(testing::TempDir() + "/unused.obj", std::string(kTriangleObj) + "v 5 5 5\n");
  EXPECT_EQ(ReadMesh(path).vertices.rows(), 4);
  EXPECT_EQ(ErrorOf([&] { LoadShape(path); }), path + ": vertex 3 is not used by any face");
  ReadMeshOptions options;
  options.require_all_vertices_used = true;
  EXPECT_EQ(ErrorOf([&] { ReadMesh(path, options); }), path + ": vertex 3 is not used by any face");
}

TEST(StreamingReader, ReadsFacesThatReferToLaterVertices) {
  const std::string dir = testing::TempDir();
  const std::string faces_first = WriteFile(dir + "/faces_first.obj", "f 1 2 3\nf 1 3 4\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n");
  const MeshData mesh = ReadMesh(faces_first);
  ASSERT_EQ(mesh.vertices.rows(), 4);
  ASSERT_EQ(mesh.faces.rows(), 2);
  EXPECT_EQ(mesh.faces(1, 2), 3);
  EXPECT_EQ(mesh.vertices(2, 1), 1.0);
  EXPECT_EQ(LoadShape(faces_first).positions, mesh.vertices);  // every vertex used, the later ones too
  const std::string past = WriteFile(dir + "/past.obj", "f 1 2 3\nf 1 2 5\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n");
  EXPECT_EQ(ErrorOf([&] { ReadMesh(past); }), past + ": face 1 has vertex index 4 out of range [0, 4)");
}

TEST(StreamingReader, RefusesTokensLongerThanItsBuffer) {
  const std::string path =
      WriteFile(testing::TempDir() + "/long.obj", "v 0." + std::string(2 << 20, '1') + " 0 0\n" + kTriangleObj);
  ExpectFileError(ErrorOf([&] { ReadMesh(path); }), path, "a token of more than 1048576 bytes");
}

TEST(StreamingReader, SkipsLongCommentLinesAndPolygonsAcrossItsBuffer) {
  // A comment line several buffers long and a polygon whose line crosses buffer
  // boundaries: both are streamed, not held.
  std::string obj = "# " + std::string(3 << 20, 'c') + "\n";
  const int n = 200000;  // a fan of n - 2 triangles around vertex 1
  std::string face = "f";
  for (int i = 0; i < n; ++i) {
    obj += "v " + std::to_string(i) + " " + std::to_string(i % 7) + " 0\n";
    face += " " + std::to_string(i + 1);
  }
  obj += face + "\n";
  const std::string path = WriteFile(testing::TempDir() + "/fan.obj", obj);
  const MeshData mesh = ReadMesh(path);
  ASSERT_EQ(mesh.vertices.rows(), n);
  ASSERT_EQ(mesh.faces.rows(), n - 2);
  EXPECT_EQ(mesh.faces(n - 3, 0), 0);
  EXPECT_EQ(mesh.faces(n - 3, 1), n - 2);
  EXPECT_EQ(mesh.faces(n - 3, 2), n - 1);
  EXPECT_EQ(mesh.vertices(n - 1, 0), n - 1);
  ASSERT_EQ(mesh.notes.size(), 1u);
  EXPECT_NE(mesh.notes[0].find("triangulated 1 polygons"), std::string::npos) << mesh.notes[0];
}

// Where the mesh does not fit in memory, ReadMesh throws its Error naming the file
// (not std::bad_alloc). In a child process whose address space is capped 4 MB above
// what it has mapped, a binary PLY whose mesh is larger than that plus the heap's free
// space (what earlier tests freed is reused without new mappings) cannot be stored.
TEST(StreamingReader, RunningOutOfMemoryIsAnErrorNamingTheFile) {
#ifdef __SANITIZE_ADDRESS__  // (scripts/sanitize.sh)
  GTEST_SKIP() << "AddressSanitizer's shadow memory needs more address space than the cap leaves";
#endif
  const std::size_t free_heap = mallinfo2().fordblks;
  const int num_vertices = static_cast<int>(std::max<std::size_t>(500000, (free_heap + (16 << 20)) / 24));
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex " + std::to_string(num_vertices) +
                    "\nproperty double x\nproperty double y\nproperty double z\nelement face 1\n"
                    "property list uchar int vertex_indices\nend_header\n";
  ply.append(std::size_t{24} * num_vertices, '\0');
  ply.push_back('\3');
  for (int v = 0; v < 3; ++v) ply.append(std::string("\0\0\0\0", 4).replace(0, 1, 1, static_cast<char>(v)));
  const std::string path = WriteFile(testing::TempDir() + "/large.ply", ply);

  const pid_t child = fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // Large blocks from fresh mappings, not from what earlier tests freed on the heap.
    mallopt(M_MMAP_THRESHOLD, 128 * 1024);
    malloc_trim(0);
    std::ifstream status("/proc/self/status");
    std::string line;
    long long vm_kb = 0;
    while (std::getline(status, line))
      if (line.rfind("VmSize:", 0) == 0) vm_kb = std::atoll(line.c_str() + 7);
    const rlimit cap = {static_cast<rlim_t>((vm_kb + 4096) * 1024), static_cast<rlim_t>((vm_kb + 4096) * 1024)};
    if (vm_kb == 0 || setrlimit(RLIMIT_AS, &cap) != 0) _exit(2);
    try {
      ReadMesh(path);
    } catch (const Error& e) {
      const std::string message = e.what();
      _exit(message.rfind(path + ": not enough memory", 0) == 0 ? 0 : 3);
    } catch (...) {
      _exit(4);
    }
    _exit(5);  // it fit after all
  }
  int status = 0;
  ASSERT_EQ(waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "2: no cap, 3: another Error, 4: another exception, 5: no error";
  EXPECT_EQ(ReadMesh(path).vertices.rows(), num_vertices);  // uncapped, it reads
}

}  // namespace
}  // namespace shellspace
