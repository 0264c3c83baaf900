// Peak memory of reading a mesh against the file's size and the mesh's, for OBJ and
// PLY, ASCII and binary (ReadMesh, mesh_io.h). Writes grid meshes of about N vertices
// (2N triangles) into a temporary folder in the three formats, then reads each in a
// fresh process of its own (this program, re-run with --read) and reports that
// process's growth of peak resident memory across the read (VmHWM before, ru_maxrss
// after). Also the file of the hostile-paths issue: one face and N - 3 vertices no face
// uses, read by LoadShape (which refuses it for its unused vertices).
//
//   build/bench/bench_read_memory [N ...]     (default: 100000 1000000)
//
// One line of JSON per file: format, vertices, triangles, file_mb, mesh_mb (24 bytes
// per vertex, 12 per triangle), peak_mb (the read's), seconds, and the ratios
// peak / mesh and peak / file.
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "shellspace/mesh_io.h"
#include "shellspace/shape.h"
#include "shellspace/types.h"

namespace {

namespace fs = std::filesystem;
using shellspace::MeshFormat;

// The process's peak resident memory so far, in MB (VmHWM of /proc/self/status).
double HighWaterMb() {
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::atof(line.c_str() + 6) / 1024.0;
  }
  return 0;
}

// The child: reads `path` (LoadShape if `shape`) and prints "peak_mb seconds ok".
int ReadChild(const std::string& path, bool shape) {
  const double before = HighWaterMb();
  const auto start = std::chrono::steady_clock::now();
  bool ok = true;
  try {
    if (shape) {
      shellspace::LoadShape(path);
    } else {
      shellspace::ReadMesh(path);
    }
  } catch (const shellspace::Error& e) {
    ok = false;
    std::fprintf(stderr, "%s\n", e.what());
  }
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rusage usage;
  getrusage(RUSAGE_SELF, &usage);
  std::printf("%.3f %.4f %d\n", usage.ru_maxrss / 1024.0 - before, seconds, ok ? 1 : 0);
  return 0;
}

// Runs `self --read PATH [shape]` and parses its line.
bool Measure(const std::string& self, const std::string& path, bool shape, double* peak_mb, double* seconds,
             bool* ok) {
  const std::string command = "'" + self + "' --read '" + path + "'" + (shape ? " shape" : "") + " 2>/dev/null";
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return false;
  int read_ok = 0;
  const int fields = std::fscanf(pipe, "%lf %lf %d", peak_mb, seconds, &read_ok);
  pclose(pipe);
  *ok = read_ok == 1;
  return fields == 3;
}

shellspace::TriangleMesh Grid(int n) {
  shellspace::TriangleMesh mesh;
  mesh.vertices.resize((n + 1) * (n + 1), 3);
  for (int y = 0; y <= n; ++y)
    for (int x = 0; x <= n; ++x) mesh.vertices.row(y * (n + 1) + x) << x / 3.0, y / 7.0, 0.001 * ((x * y) % 11);
  mesh.faces.resize(2 * n * n, 3);
  int f = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const int v00 = y * (n + 1) + x, v10 = v00 + 1, v01 = v00 + n + 1, v11 = v01 + 1;
      mesh.faces.row(f++) << v00, v10, v11;
      mesh.faces.row(f++) << v00, v11, v01;
    }
  return mesh;
}

void Report(const std::string& self, const std::string& format, const std::string& path, long long vertices,
            long long triangles, bool shape) {
  double peak = 0, seconds = 0;
  bool ok = false;
  if (!Measure(self, path, shape, &peak, &seconds, &ok)) {
    std::printf("{\"format\": \"%s\", \"error\": \"the reading process failed\"}\n", format.c_str());
    return;
  }
  const double file_mb = fs::file_size(path) / 1048576.0;
  const double mesh_mb = (24.0 * vertices + 12.0 * triangles) / 1048576.0;
  std::printf(
      "{\"format\": \"%s\", \"vertices\": %lld, \"triangles\": %lld, \"read\": %s, \"file_mb\": %.2f, "
      "\"mesh_mb\": %.2f, \"peak_mb\": %.2f, \"seconds\": %.3f, \"peak_over_mesh\": %.3f, "
      "\"peak_over_file\": %.3f}\n",
      format.c_str(), vertices, triangles, ok ? "true" : "false", file_mb, mesh_mb, peak, seconds,
      peak / mesh_mb, peak / file_mb);
  std::fflush(stdout);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc >= 3 && std::string(argv[1]) == "--read") return ReadChild(argv[2], argc >= 4);
  std::vector<long long> sizes;
  for (int i = 1; i < argc; ++i) sizes.push_back(std::atoll(argv[i]));
  if (sizes.empty()) sizes = {100000, 1000000};
  const std::string self = fs::canonical("/proc/self/exe").string();
  std::string pattern = (fs::temp_directory_path() / "shellspace_read_memory_XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) return 1;
  const fs::path dir(pattern);
  for (const long long target : sizes) {
    int n = 1;
    while (static_cast<long long>(n + 1) * (n + 1) < target) ++n;
    const shellspace::TriangleMesh grid = Grid(n);
    const long long v = grid.vertices.rows(), t = grid.faces.rows();
    const struct {
      const char* name;
      const char* file;
      MeshFormat format;
    } formats[] = {{"obj", "grid.obj", MeshFormat::kObj},
                   {"ply_ascii", "grid_ascii.ply", MeshFormat::kPlyAscii},
                   {"ply_binary", "grid_binary.ply", MeshFormat::kPlyBinary}};
    for (const auto& f : formats) {
      const std::string path = (dir / f.file).string();
      shellspace::WriteMesh(path, grid.vertices, grid.faces, f.format);
      Report(self, f.name, path, v, t, false);
      fs::remove(path);
    }
    // "v 0 0 0" lines and one face: the mesh a reader would store is all of them.
    const std::string unused = (dir / "unused.obj").string();
    {
      std::ofstream out(unused);
      for (long long i = 0; i < v; ++i) out << "v 0 0 0\n";
      out << "f 1 2 3\n";
    }
    Report(self, "obj_unused_vertices_load_shape", unused, v, 1, true);
    fs::remove(unused);
  }
  fs::remove_all(dir);
  return 0;
}
