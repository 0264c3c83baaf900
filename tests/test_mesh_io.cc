// Tests of ReadMesh / WriteMesh (OBJ, ASCII and binary PLY) and of LoadShape /
// LoadCompatiblePositions. Every fixture file is written into a fresh TempDir().
#include <gtest/gtest.h>

#include <algorithm>
#include <numeric>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "shellspace/mesh_io.h"
#include "shellspace/shape.h"
#include "test_util.h"

namespace shellspace {
namespace {

namespace fs = std::filesystem;

std::uint64_t Bits(double value) {
  std::uint64_t bits;
  std::memcpy(&bits, &value, sizeof(bits));
  return bits;
}

template <typename T>
void AppendLittleEndian(std::string* bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));  // the test hosts are little-endian
  bytes->append(raw, sizeof(T));
}

template <typename T>
void AppendBigEndian(std::string* bytes, T value) {
  char raw[sizeof(T)];
  std::memcpy(raw, &value, sizeof(T));
  for (int b = static_cast<int>(sizeof(T)) - 1; b >= 0; --b) bytes->push_back(raw[b]);
}

constexpr char kTrianglePlyHeader[] =
    "ply\nformat ascii 1.0\n"
    "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n";

// A counterclockwise grid of nx x ny quads split into triangles, in the z = 0 plane.
TriangleMesh Grid(int nx, int ny) {
  TriangleMesh mesh;
  mesh.vertices.resize((nx + 1) * (ny + 1), 3);
  for (int y = 0; y <= ny; ++y) {
    for (int x = 0; x <= nx; ++x) mesh.vertices.row(y * (nx + 1) + x) << x / 3.0, y / 7.0, 0.0;
  }
  mesh.faces.resize(2 * nx * ny, 3);
  int f = 0;
  for (int y = 0; y < ny; ++y) {
    for (int x = 0; x < nx; ++x) {
      const int v00 = y * (nx + 1) + x, v10 = v00 + 1, v01 = v00 + nx + 1, v11 = v01 + 1;
      mesh.faces.row(f++) << v00, v10, v11;
      mesh.faces.row(f++) << v00, v11, v01;
    }
  }
  return mesh;
}

class MeshIoTest : public ::testing::Test {
 protected:
  std::string PathOf(const std::string& name) const { return dir_ + "/" + name; }

  std::string WriteFile(const std::string& name, const std::string& bytes) const {
    const std::string path = PathOf(name);
    std::ofstream out(path, std::ios::binary);
    out << bytes;
    EXPECT_TRUE(out.good()) << path;
    return path;
  }

  static std::string ReadBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream bytes;
    bytes << in.rdbuf();
    return bytes.str();
  }

  // The message of the Error ReadMesh throws, or "(no error)".
  static std::string ReadError(const std::string& path) {
    try {
      ReadMesh(path);
    } catch (const Error& e) {
      return e.what();
    }
    return "(no error)";
  }

  // The error names the file first and contains every one of `words`.
  static void ExpectReadError(const std::string& path, std::initializer_list<std::string> words) {
    const std::string message = ReadError(path);
    EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
    for (const std::string& word : words) EXPECT_NE(message.find(word), std::string::npos) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  }

  static std::string WriteError(const std::string& path, const Positions& vertices, const Faces& faces,
                                MeshFormat format = MeshFormat::kFromExtension) {
    try {
      WriteMesh(path, vertices, faces, format);
    } catch (const Error& e) {
      return e.what();
    }
    return "(no error)";
  }

  std::vector<std::string> DirectoryEntries() const {
    std::vector<std::string> names;
    for (const auto& entry : fs::directory_iterator(dir_)) names.push_back(entry.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
  }

  const std::string dir_ = testing::TempDir();
};

// ---------------------------------------------------------------------------
// Round trips.

struct RoundTripCase {
  const char* extension;
  MeshFormat format;
  const char* header_marker;  // expected in the written file
};

class MeshIoRoundTrip : public MeshIoTest, public ::testing::WithParamInterface<RoundTripCase> {};

TEST_P(MeshIoRoundTrip, BitExact) {
  std::vector<double> values = {1.0 / 3.0,
                                M_PI * 1e-300,
                                -0.0,
                                0.0,
                                1e300,
                                -1e300,
                                0.1,
                                -2.0 / 3.0,
                                std::numeric_limits<double>::max(),
                                std::numeric_limits<double>::lowest(),
                                std::numeric_limits<double>::min(),
                                std::numeric_limits<double>::denorm_min(),
                                std::nextafter(1.0, 2.0),
                                123456789.123456789,
                                -1e-7};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> mantissa(-1.0, 1.0);
  std::uniform_int_distribution<int> exponent(-1000, 1000);
  std::uniform_int_distribution<std::uint64_t> bits;
  for (int n = 0; n < 300; ++n) values.push_back(std::ldexp(mantissa(rng), exponent(rng)));
  while (values.size() % 3 != 0 || values.size() < 600) {  // random bit patterns
    const std::uint64_t b = bits(rng);
    double value;
    std::memcpy(&value, &b, sizeof(value));
    if (std::isfinite(value)) values.push_back(value);
  }
  const int m = static_cast<int>(values.size() / 3);
  Positions vertices(m, 3);
  for (int i = 0; i < 3 * m; ++i) vertices.data()[i] = values[i];
  Faces faces(m - 2, 3);
  for (int f = 0; f < m - 2; ++f) faces.row(f) << f, f + 2, f + 1;

  const std::string path = PathOf(std::string("mesh.") + GetParam().extension);
  WriteMesh(path, vertices, faces, GetParam().format);
  EXPECT_NE(ReadBytes(path).find(GetParam().header_marker), std::string::npos);

  const MeshData read = ReadMesh(path);
  ASSERT_EQ(read.vertices.rows(), m);
  for (int i = 0; i < 3 * m; ++i) {
    EXPECT_EQ(Bits(read.vertices.data()[i]), Bits(values[i])) << "value " << i << " = " << values[i];
  }
  EXPECT_EQ(read.faces, faces);
  EXPECT_TRUE(read.notes.empty());
  EXPECT_EQ(DirectoryEntries(), std::vector<std::string>{"mesh." + std::string(GetParam().extension)});
}

INSTANTIATE_TEST_SUITE_P(
    Formats, MeshIoRoundTrip,
    ::testing::Values(RoundTripCase{"obj", MeshFormat::kFromExtension, "\nv "},
                      RoundTripCase{"obj", MeshFormat::kObj, "\nv "},
                      RoundTripCase{"ply", MeshFormat::kPlyAscii, "format ascii 1.0\n"},
                      RoundTripCase{"ply", MeshFormat::kFromExtension, "format binary_little_endian 1.0\n"},
                      RoundTripCase{"PLY", MeshFormat::kPlyBinary, "property double x\n"}),
    [](const ::testing::TestParamInfo<RoundTripCase>& param_info) {
      return std::string(param_info.param.extension) + "_" +
             std::to_string(static_cast<int>(param_info.param.format));
    });

TEST_F(MeshIoTest, ExplicitFormatOverridesExtension) {
  const TriangleMesh grid = Grid(2, 2);
  const std::string path = PathOf("mesh.txt");
  WriteMesh(path, grid.vertices, grid.faces, MeshFormat::kObj);
  fs::copy_file(path, PathOf("copy.obj"));
  const MeshData read = ReadMesh(PathOf("copy.obj"));
  EXPECT_EQ(read.vertices, grid.vertices);
  EXPECT_EQ(read.faces, grid.faces);
}

TEST_F(MeshIoTest, OverwritesAnExistingFile) {
  const TriangleMesh small = Grid(1, 1), large = Grid(3, 2);
  const std::string path = PathOf("mesh.ply");
  WriteMesh(path, small.vertices, small.faces);
  WriteMesh(path, large.vertices, large.faces);
  EXPECT_EQ(ReadMesh(path).faces, large.faces);
  EXPECT_EQ(DirectoryEntries(), std::vector<std::string>{"mesh.ply"});
}

// ---------------------------------------------------------------------------
// Files from other writers.

TEST_F(MeshIoTest, AsciiPlyWithExtraProperties) {
  const std::string path = WriteFile("extra.ply",
                                     "ply\nformat ascii 1.0\ncomment made by hand\nobj_info nothing\n"
                                     "element vertex 4\n"
                                     "property float x\nproperty float y\nproperty float z\n"
                                     "property float nx\nproperty float ny\nproperty float nz\n"
                                     "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                                     "property float confidence\n"
                                     "element face 2\nproperty list uchar int vertex_indices\n"
                                     "property uchar red\nproperty uchar green\nproperty uchar blue\n"
                                     "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
                                     "end_header\n"
                                     "0 0 0 0 0 1 255 0 0 0.5\n"
                                     "1.5 0 0 0 0 1 0 255 0 0.5\n"
                                     "1.5 1.25 0 0 0 1 0 0 255 0.5\n"
                                     "0 1.25 -0.125 0 0 1 10 20 30 1\n"
                                     "3 0 1 2 1 2 3\n"
                                     "3 0 2 3 4 5 6\n"
                                     "0 1\n");
  const MeshData mesh = ReadMesh(path);
  Positions expected(4, 3);
  expected << 0, 0, 0, 1.5, 0, 0, 1.5, 1.25, 0, 0, 1.25, -0.125;
  EXPECT_EQ(mesh.vertices, expected);
  Faces faces(2, 3);
  faces << 0, 1, 2, 0, 2, 3;
  EXPECT_EQ(mesh.faces, faces);
  EXPECT_TRUE(mesh.notes.empty());
}

TEST_F(MeshIoTest, DataAfterTheLastPlyElementIsNoted) {
  const MeshData mesh = ReadMesh(
      WriteFile("trailing.ply", std::string(kTrianglePlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n7 7\n"));
  EXPECT_EQ(mesh.faces.rows(), 1);
  EXPECT_EQ(mesh.notes, std::vector<std::string>{"ignored data after the last PLY element"});
  const MeshData clean = ReadMesh(
      WriteFile("clean.ply", std::string(kTrianglePlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n\n \n"));
  EXPECT_TRUE(clean.notes.empty());
}

TEST_F(MeshIoTest, BinaryLittleEndianPlyWithFloatsAndUintIndices) {
  std::string bytes =
      "ply\r\nformat binary_little_endian 1.0\r\n"
      "element vertex 3\r\nproperty float x\r\nproperty short tag\r\nproperty float y\r\n"
      "property float z\r\nproperty double quality\r\n"
      "element face 1\r\nproperty uchar flags\r\nproperty list uchar uint vertex_index\r\nend_header\r\n";
  const float coordinates[3][3] = {{0.f, 0.f, 0.f}, {0.1f, 0.f, 2.f}, {0.f, -3.5f, 1e-30f}};
  for (const auto& c : coordinates) {
    AppendLittleEndian(&bytes, c[0]);
    AppendLittleEndian<std::int16_t>(&bytes, -7);
    AppendLittleEndian(&bytes, c[1]);
    AppendLittleEndian(&bytes, c[2]);
    AppendLittleEndian(&bytes, 0.25);
  }
  AppendLittleEndian<std::uint8_t>(&bytes, 9);
  AppendLittleEndian<std::uint8_t>(&bytes, 3);
  for (std::uint32_t v : {2u, 0u, 1u}) AppendLittleEndian(&bytes, v);
  const MeshData mesh = ReadMesh(WriteFile("floats.ply", bytes));
  ASSERT_EQ(mesh.vertices.rows(), 3);
  for (int v = 0; v < 3; ++v) {
    for (int a = 0; a < 3; ++a) EXPECT_EQ(mesh.vertices(v, a), static_cast<double>(coordinates[v][a]));
  }
  Faces faces(1, 3);
  faces << 2, 0, 1;
  EXPECT_EQ(mesh.faces, faces);
}

TEST_F(MeshIoTest, BinaryBigEndianPlyWithIntListLengthsAndAQuad) {
  std::string bytes =
      "ply\nformat binary_big_endian 1.0\n"
      "element vertex 4\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 1\nproperty list int int vertex_indices\nend_header\n";
  const double coordinates[4][3] = {{0, 0, 0}, {1.0 / 3, 0, 0}, {1.0 / 3, 1e-300, 0}, {0, 1e-300, -0.0}};
  for (const auto& c : coordinates) {
    for (double x : c) AppendBigEndian(&bytes, x);
  }
  AppendBigEndian<std::int32_t>(&bytes, 4);
  for (std::int32_t v : {0, 1, 2, 3}) AppendBigEndian(&bytes, v);
  const MeshData mesh = ReadMesh(WriteFile("big.ply", bytes));
  ASSERT_EQ(mesh.vertices.rows(), 4);
  for (int v = 0; v < 4; ++v) {
    for (int a = 0; a < 3; ++a) EXPECT_EQ(Bits(mesh.vertices(v, a)), Bits(coordinates[v][a]));
  }
  Faces faces(2, 3);
  faces << 0, 1, 2, 0, 2, 3;
  EXPECT_EQ(mesh.faces, faces);
  ASSERT_EQ(mesh.notes.size(), 1u);
  EXPECT_EQ(mesh.notes[0], "triangulated 1 polygons with more than 3 vertices into 2 triangles");
}

TEST_F(MeshIoTest, ObjWithNormalsTexturesSlashesTabsAndRelativeIndices) {
  for (const std::string eol : {"\n", "\r\n"}) {
    const std::string text = "# comment" + eol + "mtllib x.mtl" + eol + "o thing" + eol + "v 0 0 0" + eol +
                             "v 1 0 0" + eol + "v\t1\t1\t0" + eol + "v 0 1 0 1.0" + eol + "vt 0 0" + eol +
                             "vn 0 0 1" + eol + "g group" + eol + "usemtl material" + eol + "s off" + eol +
                             "f 1/1/1 2/1/1 3/1/1" + eol +          // (0, 1, 2)
                             "f 1//1\t3//1\t4//1" + eol +           // (0, 2, 3), tab separated
                             "f 2/1 3/1 4/1" + eol +                // (1, 2, 3)
                             "f -4 -3 -1" + eol +                   // relative to 4 vertices: (0, 1, 3)
                             "l 1 2 3" + eol +                      // a polyline, ignored
                             "v 5 5 5" + eol + "f -1 -3 -2" + eol;  // relative to 5: (4, 2, 3)
    const MeshData mesh = ReadMesh(WriteFile("normals.obj", text));
    Positions vertices(5, 3);
    vertices << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0, 5, 5, 5;
    EXPECT_EQ(mesh.vertices, vertices);
    Faces faces(5, 3);
    faces << 0, 1, 2, 0, 2, 3, 1, 2, 3, 0, 1, 3, 4, 2, 3;
    EXPECT_EQ(mesh.faces, faces);
    EXPECT_EQ(mesh.notes, std::vector<std::string>{"ignored 1 polyline ('l') statements"});
  }
}

TEST_F(MeshIoTest, PolygonsAreFanTriangulatedWithANote) {
  const std::string path = WriteFile("polygons.obj",
                                     "v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\n"
                                     "f 1 2 3 4\n"    // quad
                                     "f 1 2 3 4 5\n"  // pentagon
                                     "f 1 3 5\n");    // triangle
  const MeshData mesh = ReadMesh(path);
  Faces faces(6, 3);
  faces << 0, 1, 2, 0, 2, 3, 0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 2, 4;
  EXPECT_EQ(mesh.faces, faces);
  EXPECT_EQ(mesh.notes,
            std::vector<std::string>{"triangulated 2 polygons with more than 3 vertices into 5 triangles"});
}

TEST_F(MeshIoTest, CgalPrintsNothing) {
  const std::string good =
      WriteFile("good.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nvt 0 0\nf 1//1 2//1 3//1\n");
  const std::vector<std::string> bad = {WriteFile("bad1.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nfoo\nf 1 2 3\n"),
                                        WriteFile("bad2.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n"),
                                        WriteFile("bad3.ply", "ply\nformat ascii 1.0\nend_header\n"),
                                        WriteFile("bad4.ply", std::string(kTrianglePlyHeader) + "0 0 0\n"),
                                        WriteFile("bad5.ply", "not a ply"),
                                        PathOf("missing.obj")};
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  EXPECT_NO_THROW(ReadMesh(good));
  for (const std::string& path : bad) EXPECT_THROW(ReadMesh(path), Error) << path;
  const std::string out = ::testing::internal::GetCapturedStdout();
  const std::string err = ::testing::internal::GetCapturedStderr();
  EXPECT_EQ(out, "");
  EXPECT_EQ(err, "");
}

// ---------------------------------------------------------------------------
// Files that must be rejected, each with the path and the problem in the message.

TEST_F(MeshIoTest, RejectsMissingEmptyAndDirectory) {
  ExpectReadError(PathOf("missing.ply"), {"does not exist"});
  ExpectReadError(WriteFile("empty.ply", ""), {"empty file"});
  ExpectReadError(WriteFile("empty.obj", ""), {"empty file"});
  fs::create_directory(PathOf("folder.obj"));
  ExpectReadError(PathOf("folder.obj"), {"directory"});
}

TEST_F(MeshIoTest, RejectsUnknownExtensions) {
  ExpectReadError(WriteFile("mesh.stl", "solid x\n"), {"extension", "'stl'"});
  ExpectReadError(WriteFile("mesh", "v 0 0 0\n"), {"extension"});
  ExpectReadError(PathOf("missing.off"), {"extension", "'off'"});
}

TEST_F(MeshIoTest, RejectsTruncatedAsciiPly) {
  const TriangleMesh grid = Grid(4, 3);
  const std::string full_path = PathOf("full.ply");
  WriteMesh(full_path, grid.vertices, grid.faces, MeshFormat::kPlyAscii);
  const std::string full = ReadBytes(full_path);
  ASSERT_EQ(ReadMesh(full_path).faces, grid.faces);
  const std::size_t last_line = full.rfind('\n', full.size() - 2) + 1;
  ExpectReadError(WriteFile("no_last_line.ply", full.substr(0, last_line)), {"truncated", "face 23 of 24"});
  ExpectReadError(WriteFile("half.ply", full.substr(0, full.size() / 2)), {"truncated"});
  ExpectReadError(WriteFile("header_only.ply", full.substr(0, full.find("end_header\n") + 11)),
                  {"truncated"});
  ExpectReadError(WriteFile("cut_header.ply", full.substr(0, full.find("end_header"))), {"end_header"});
}

TEST_F(MeshIoTest, RejectsTruncatedBinaryPly) {
  const TriangleMesh grid = Grid(4, 3);
  const std::string full_path = PathOf("full.ply");
  WriteMesh(full_path, grid.vertices, grid.faces, MeshFormat::kPlyBinary);
  const std::string full = ReadBytes(full_path);
  const std::size_t body = full.find("end_header\n") + 11;
  ExpectReadError(WriteFile("minus1.ply", full.substr(0, full.size() - 1)), {"truncated", "face 23 of 24"});
  ExpectReadError(WriteFile("in_vertices.ply", full.substr(0, body + 8 * 3 * 5 + 4)),
                  {"declares 20 vertex items", "truncated"});
  ExpectReadError(WriteFile("half.ply", full.substr(0, full.size() / 2)), {"truncated"});

  // Faces first: their lists are longer than the header check assumes, so the
  // truncated vertices are found by the walk over the data.
  std::string faces_first =
      "ply\nformat binary_little_endian 1.0\nelement face 1\nproperty list uchar int vertex_indices\n"
      "element vertex 3\nproperty double x\nproperty double y\nproperty double z\nend_header\n";
  AppendLittleEndian<std::uint8_t>(&faces_first, 3);
  for (std::int32_t v : {0, 1, 2}) AppendLittleEndian(&faces_first, v);
  for (double x : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0}) AppendLittleEndian(&faces_first, x);
  ASSERT_EQ(ReadMesh(WriteFile("faces_first.ply", faces_first)).vertices(1, 0), 1.0);
  ExpectReadError(WriteFile("faces_first_cut.ply", faces_first.substr(0, faces_first.size() - 11)),
                  {"truncated PLY data: the file ends in vertex 2 of 3"});
}

TEST_F(MeshIoTest, RejectsBinaryGarbage) {
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> byte(0, 255);
  for (int trial = 0; trial < 5; ++trial) {
    std::string garbage(4096, '\0');
    for (char& c : garbage) c = static_cast<char>(byte(rng));
    ExpectReadError(WriteFile("garbage.ply", garbage), {"not a PLY file"});
    ExpectReadError(WriteFile("garbage.obj", garbage), {});
    // A valid header followed by garbage of the wrong length.
    ExpectReadError(WriteFile("garbage_body.ply",
                              "ply\nformat binary_little_endian 1.0\n"
                              "element vertex 4\nproperty double x\nproperty double y\n"
                              "property double z\nelement face 1\n"
                              "property list uchar int vertex_indices\nend_header\n" +
                                  garbage.substr(0, 80)),
                    {"truncated"});
  }
}

TEST_F(MeshIoTest, RejectsOutOfRangeIndices) {
  const std::string obj_vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  // One past the end is what CGAL's own OBJ check misses.
  ExpectReadError(WriteFile("one_past.obj", obj_vertices + "f 1 2 4\n"),
                  {"face 0 has vertex index 3 out of range [0, 3)"});
  ExpectReadError(WriteFile("far.obj", obj_vertices + "f 1 2 3\nf 1 2 99\n"),
                  {"face 1 has vertex index 98 out of range [0, 3)"});
  ExpectReadError(WriteFile("before_first.obj", obj_vertices + "f -4 1 2\n"),
                  {"face 0 has vertex index -1 out of range"});
  ExpectReadError(WriteFile("past.ply", std::string(kTrianglePlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n"),
                  {"face 0 has vertex index 3 out of range [0, 3)"});
  ExpectReadError(
      WriteFile("negative.ply", std::string(kTrianglePlyHeader) + "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n"),
      {"face 0 has vertex index -1 out of range [0, 3)"});
}

TEST_F(MeshIoTest, RejectsNonFiniteCoordinates) {
  const std::string header = kTrianglePlyHeader;
  for (const std::string value : {"nan", "-nan", "inf", "-inf", "1e999", "infinity"}) {
    ExpectReadError(WriteFile("ascii.ply", header + "0 0 0\n1 " + value + " 0\n0 1 0\n3 0 1 2\n"),
                    {"vertex 1 has a non-finite coordinate (y = " + value + ")"});
    ExpectReadError(WriteFile("text.obj", "v 0 0 0\nv 1 0 0\nv 0 1 " + value + "\nf 1 2 3\n"),
                    {"vertex 2 has a non-finite coordinate (z = " + value + ") (line 3)"});
  }
  std::string binary =
      "ply\nformat binary_little_endian 1.0\n"
      "element vertex 3\nproperty double x\nproperty double y\nproperty double z\n"
      "element face 1\nproperty list uchar int vertex_indices\nend_header\n";
  const double inf = std::numeric_limits<double>::infinity();
  for (double x : {0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, -inf}) AppendLittleEndian(&binary, x);
  AppendLittleEndian<std::uint8_t>(&binary, 3);
  for (std::int32_t v : {0, 1, 2}) AppendLittleEndian(&binary, v);
  ExpectReadError(WriteFile("inf.ply", binary), {"vertex 2 has a non-finite coordinate (z = -inf)"});
  const std::size_t x1 = binary.size() - 13 - 6 * 8;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  binary.replace(x1, 8, reinterpret_cast<const char*>(&nan), 8);
  ExpectReadError(WriteFile("nan.ply", binary), {"vertex 1 has a non-finite coordinate (x = nan)"});
}

// A corrupt count must fail at once, neither looping over nor allocating for it.
TEST_F(MeshIoTest, RejectsHugeCountsFast) {
  const auto start = std::chrono::steady_clock::now();
  ExpectReadError(WriteFile("huge_vertices.ply",
                            "ply\nformat ascii 1.0\nelement vertex 100000000000\nproperty float x\n"
                            "property float y\nproperty float z\nelement face 1\n"
                            "property list uchar int vertex_indices\nend_header\n0 0 0\n"),
                  {"100000000000 vertex", "truncated"});
  ExpectReadError(WriteFile("huge_binary.ply",
                            "ply\nformat binary_little_endian 1.0\nelement vertex 100000000000\n"
                            "property float x\nproperty float y\nproperty float z\nend_header\n0123456789ab"),
                  {"100000000000 vertex", "truncated"});
  // No properties: CGAL would spin 10^10 times doing nothing.
  const std::string triangle_header = kTrianglePlyHeader;
  ExpectReadError(
      WriteFile("empty_elements.ply", "ply\nformat ascii 1.0\nelement junk 10000000000\n" +
                                          triangle_header.substr(triangle_header.find("element")) +
                                          "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
      {"10000000000 junk"});
  // A 32-bit list length: CGAL would resize the face to 2^31 - 1 indices (8 GB).
  std::string binary =
      "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
      "property float z\nelement face 1\nproperty list int int vertex_indices\nend_header\n";
  for (int i = 0; i < 9; ++i) AppendLittleEndian(&binary, 0.5f);
  AppendLittleEndian<std::int32_t>(&binary, 2147483647);
  for (std::int32_t v : {0, 1, 2}) AppendLittleEndian(&binary, v);
  ExpectReadError(WriteFile("huge_list.ply", binary), {"truncated", "face 0 of 1"});
  binary.replace(binary.size() - 16, 4, "\xff\xff\xff\xff", 4);
  ExpectReadError(WriteFile("negative_list.ply", binary), {"negative list length -1"});
  ExpectReadError(WriteFile("huge_ascii_list.ply",
                            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                            "property float z\nelement face 1\nproperty list uint int vertex_indices\n"
                            "end_header\n0 0 0\n1 0 0\n0 1 0\n4000000000 0 1 2\n"),
                  {"truncated", "face 0 of 1"});
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(), 2.0);
}

TEST_F(MeshIoTest, RejectsFacesWithFewerThanThreeVertices) {
  ExpectReadError(WriteFile("two.ply", std::string(kTrianglePlyHeader) + "0 0 0\n1 0 0\n0 1 0\n2 0 1\n"),
                  {"face 0 has only 2 vertices"});
  ExpectReadError(WriteFile("two.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 2\n"),
                  {"face 1 has only 2 vertices"});
  ExpectReadError(WriteFile("none.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf\n"),
                  {"face 1 has only 0 vertices"});
}

TEST_F(MeshIoTest, RejectsMeshesWithoutVerticesOrFaces) {
  ExpectReadError(WriteFile("no_faces.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), {"no faces"});
  ExpectReadError(WriteFile("comments.obj", "# nothing here\n"), {"no vertices"});
  ExpectReadError(WriteFile("no_faces.ply",
                            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
                            "property float y\nproperty float z\nelement face 0\n"
                            "property list uchar int vertex_indices\nend_header\n0 0 0\n"),
                  {"no faces"});
  ExpectReadError(WriteFile("no_vertex_element.ply", "ply\nformat ascii 1.0\nend_header\n"), {"no vertices"});
}

TEST_F(MeshIoTest, RejectsPlyHeadersCgalWouldMisread) {
  const auto ply = [](const std::string& properties) {
    return "ply\nformat ascii 1.0\nelement vertex 3\n" + properties +
           "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 "
           "2\n";
  };
  // CGAL: zeros for a missing z, a null dereference for an int x.
  ExpectReadError(WriteFile("no_z.ply", ply("property float x\nproperty float y\nproperty float w\n")),
                  {"vertex property 'z' is missing"});
  ExpectReadError(WriteFile("int_x.ply", ply("property int x\nproperty float y\nproperty float z\n")),
                  {"vertex property 'x' has type int"});
  ExpectReadError(WriteFile("int64.ply", ply("property int64 x\nproperty float y\nproperty float z\n")),
                  {"line 4", "unsupported property type 'int64'"});
  ExpectReadError(
      WriteFile("float_length.ply", ply("property float x\nproperty float y\nproperty list float int z\n")),
      {"list length type 'float'"});
  ExpectReadError(WriteFile("orphan.ply", "ply\nformat ascii 1.0\nproperty float x\nend_header\n"),
                  {"line 3", "property before any element"});
  ExpectReadError(WriteFile("blank.ply", "ply\nformat ascii 1.0\n\nend_header\n"), {"line 3", "empty line"});
  ExpectReadError(WriteFile("keyword.ply", "ply\nformat ascii 1.0\nelemnt vertex 3\nend_header\n"),
                  {"unknown keyword 'elemnt'"});
  ExpectReadError(WriteFile("format.ply", "ply\nformat binary 1.0\nend_header\n"), {"line 2", "format"});
  ExpectReadError(WriteFile("count.ply", "ply\nformat ascii 1.0\nelement vertex -3\nend_header\n"),
                  {"line 3", "element <name> <count>"});
  ExpectReadError(WriteFile("ushort_indices.ply",
                            "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
                            "property float z\nelement face 1\nproperty list uchar ushort vertex_indices\n"
                            "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"),
                  {"no 'vertex_indices'"});
}

TEST_F(MeshIoTest, RejectsMalformedAsciiPlyValues) {
  const std::string header = kTrianglePlyHeader;
  ExpectReadError(WriteFile("word.ply", header + "0 0 0\n1 abc 0\n0 1 0\n3 0 1 2\n"),
                  {"malformed PLY data: vertex 1, property 'y': 'abc' is not a number"});
  ExpectReadError(WriteFile("real_index.ply", header + "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n"),
                  {"face 0", "'1.5' is not an integer"});
  // CGAL would read the uchar length 259 as 3.
  ExpectReadError(WriteFile("length.ply", header + "0 0 0\n1 0 0\n0 1 0\n259 0 1 2\n"),
                  {"'259' is out of range for uchar"});
}

TEST_F(MeshIoTest, RejectsMalformedObjLines) {
  const std::string vertices = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  // Each of these CGAL reads without complaint, as something else.
  ExpectReadError(WriteFile("zero.obj", vertices + "f 0 1 2\n"), {"line 4", "invalid face vertex '0'"});
  ExpectReadError(WriteFile("real.obj", vertices + "f 1 2 3.5\n"), {"line 4", "invalid face vertex '3.5'"});
  ExpectReadError(WriteFile("word.obj", vertices + "f 1 2 3 x\n"), {"invalid face vertex 'x'"});
  ExpectReadError(WriteFile("overflow.obj", vertices + "f 1 2 3 99999999999\n"),
                  {"invalid face vertex '99999999999'"});
  ExpectReadError(WriteFile("short_vertex.obj", "v 0 0\n" + vertices + "f 1 2 3\n"),
                  {"vertex 0 has fewer than 3 coordinates (line 1)"});
  ExpectReadError(WriteFile("word_vertex.obj", vertices + "v 0 zero 0\nf 1 2 3\n"),
                  {"vertex 3 has a malformed coordinate 'zero' (line 4)"});
  ExpectReadError(WriteFile("statement.obj", vertices + "foo 1 2\nf 1 2 3\n"),
                  {"line 4: unsupported OBJ statement 'foo'"});
  ExpectReadError(WriteFile("last_statement.obj", vertices + "f 1 2 3\nbar\n"),
                  {"line 5: unsupported OBJ statement 'bar'"});
  ExpectReadError(WriteFile("ply.obj", std::string(kTrianglePlyHeader)),
                  {"line 1: unsupported OBJ statement 'ply'"});
}

// ---------------------------------------------------------------------------
// Writing failures.

TEST_F(MeshIoTest, WriteIntoMissingFolderFails) {
  const TriangleMesh grid = Grid(1, 1);
  const std::string path = PathOf("missing/mesh.ply");
  const std::string message = WriteError(path, grid.vertices, grid.faces);
  EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << message;
  EXPECT_NE(message.find("does not exist"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(PathOf("missing")));
  EXPECT_TRUE(DirectoryEntries().empty());
}

TEST_F(MeshIoTest, FailedWritesKeepTheExistingFile) {
  const TriangleMesh good = Grid(2, 1);
  const std::string path = PathOf("mesh.obj");
  WriteMesh(path, good.vertices, good.faces);
  const std::string before = ReadBytes(path);

  Positions nan_vertices = good.vertices;
  nan_vertices(3, 1) = std::numeric_limits<double>::quiet_NaN();
  std::string message = WriteError(path, nan_vertices, good.faces);
  EXPECT_EQ(message, path + ": vertex 3 has a non-finite coordinate (y = nan)");

  Faces bad_faces = good.faces;
  bad_faces(2, 2) = 6;
  message = WriteError(path, good.vertices, bad_faces);
  EXPECT_EQ(message, path + ": face 2 has vertex index 6 out of range [0, 6)");
  bad_faces(2, 2) = -2;
  message = WriteError(path, good.vertices, bad_faces);
  EXPECT_EQ(message, path + ": face 2 has vertex index -2 out of range [0, 6)");

  message = WriteError(path, Positions(0, 3), Faces(0, 3));
  EXPECT_EQ(message, path + ": mesh has no vertices");

  EXPECT_EQ(ReadBytes(path), before);
  EXPECT_EQ(DirectoryEntries(), std::vector<std::string>{"mesh.obj"});
}

TEST_F(MeshIoTest, FailedRenameLeavesNoTemporaryFile) {
  // The target is a non-empty folder, so only the final rename fails.
  const std::string path = PathOf("taken.ply");
  fs::create_directory(path);
  const std::string inside = WriteFile("taken.ply/keep", "x");
  const TriangleMesh grid = Grid(2, 2);
  const std::string message = WriteError(path, grid.vertices, grid.faces);
  EXPECT_EQ(message.rfind(path + ": cannot move the written file into place", 0), 0u) << message;
  EXPECT_EQ(DirectoryEntries(), std::vector<std::string>{"taken.ply"});
  EXPECT_EQ(ReadBytes(inside), "x");
}

TEST_F(MeshIoTest, WriteRejectsUnknownExtension) {
  const TriangleMesh grid = Grid(1, 1);
  const std::string message = WriteError(PathOf("mesh.stl"), grid.vertices, grid.faces);
  EXPECT_NE(message.find("extension 'stl'"), std::string::npos) << message;
  EXPECT_TRUE(DirectoryEntries().empty());
}

TEST(MeshIo, MeshExtension) {
  EXPECT_EQ(MeshExtension("a/b.PLY"), "ply");
  EXPECT_EQ(MeshExtension("c.Obj"), "obj");
  EXPECT_EQ(MeshExtension("x.tar.gz"), "gz");
  EXPECT_EQ(MeshExtension("dir.d/mesh"), "");
  EXPECT_EQ(MeshExtension("mesh."), "");
  EXPECT_EQ(MeshExtension(".ply"), "");
}

// ---------------------------------------------------------------------------
// Third-party data.

TEST(MeshIoSharedData, ReadsNeutralFace) {
  const std::string path = testing::SharedDataPath("faces/neutral.ply");
  if (path.empty()) GTEST_SKIP() << "../shared/data absent: faces/neutral.ply not found";
  const MeshData mesh = ReadMesh(path);  // its reading time: bench/bench_mesh_io
  EXPECT_EQ(mesh.vertices.rows(), 7118);
  EXPECT_EQ(mesh.faces.rows(), 14037);
  EXPECT_TRUE(mesh.notes.empty());
  // float coordinates in millimetres, as in the file's first line.
  EXPECT_EQ(mesh.vertices(0, 0), static_cast<double>(106.26671f));
  EXPECT_EQ(mesh.vertices(0, 2), static_cast<double>(1222.3008f));
}

// ---------------------------------------------------------------------------
// LoadShape and LoadCompatiblePositions.

class MeshIoShape : public MeshIoTest {};

TEST_F(MeshIoShape, LoadShapeBuildsTheTopology) {
  const TriangleMesh grid = Grid(3, 2);
  const std::string path = PathOf("grid.ply");
  WriteMesh(path, grid.vertices, grid.faces);
  const Shape shape = LoadShape(path);
  EXPECT_EQ(shape.positions, grid.vertices);
  EXPECT_EQ(shape.topology.faces, grid.faces);
  EXPECT_EQ(shape.topology.num_vertices, 12);
  EXPECT_EQ(shape.topology.boundary_loops.size(), 1u);
  EXPECT_TRUE(shape.notes.empty());
}

TEST_F(MeshIoShape, LoadShapeKeepsReadingNotes) {
  const Shape shape = LoadShape(WriteFile("quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n"));
  EXPECT_EQ(shape.topology.num_faces(), 2);
  EXPECT_EQ(shape.topology.hinges.size(), 1u);
  EXPECT_EQ(shape.notes,
            std::vector<std::string>{"triangulated 1 polygons with more than 3 vertices into 2 triangles"});
}

TEST_F(MeshIoShape, LoadShapeNamesTheFileInTopologyErrors) {
  const std::string path = WriteFile("fin.obj",
                                     "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\n"
                                     "f 1 2 3\nf 2 1 4\nf 2 1 5\n");
  try {
    LoadShape(path);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), path + ": edge (0, 1) has 3 incident faces (non-manifold edge)");
  }
  try {  // ReadMesh errors pass through unchanged
    LoadShape(PathOf("missing.obj"));
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), PathOf("missing.obj") + ": file does not exist");
  }
}

TEST_F(MeshIoShape, LoadCompatiblePositions) {
  const TriangleMesh grid = Grid(3, 2);
  const Shape reference = LoadShape([&] {
    WriteMesh(PathOf("reference.ply"), grid.vertices, grid.faces);
    return PathOf("reference.ply");
  }());
  std::mt19937 rng(5);
  const Positions moved = testing::Perturb(grid.vertices, 0.1, &rng);
  WriteMesh(PathOf("moved.obj"), moved, grid.faces);
  EXPECT_EQ(LoadCompatiblePositions(PathOf("moved.obj"), reference.topology), moved);

  const auto error = [&](const std::string& path) {
    try {
      LoadCompatiblePositions(path, reference.topology);
    } catch (const Error& e) {
      return std::string(e.what());
    }
    return std::string("(no error)");
  };
  const TriangleMesh other = Grid(2, 3);  // also 12 vertices
  WriteMesh(PathOf("other.ply"), other.vertices, other.faces);
  EXPECT_EQ(error(PathOf("other.ply")),
            PathOf("other.ply") + ": face 0 (0, 1, 4) is not a triangle of the reference mesh");

  // The same oriented triangles, shuffled and rotated cyclically, are the same surface.
  std::vector<int> order(grid.faces.rows());
  std::iota(order.begin(), order.end(), 0);
  std::shuffle(order.begin(), order.end(), rng);
  Faces same = grid.faces(order, Eigen::all);
  for (Eigen::Index f = 0; f < same.rows(); ++f)
    for (int r = 0; r < f % 3; ++r) same.row(f) = Eigen::RowVector3i(same(f, 1), same(f, 2), same(f, 0)).eval();
  ASSERT_NE(same, grid.faces);
  WriteMesh(PathOf("rotated.obj"), moved, same);
  EXPECT_EQ(LoadCompatiblePositions(PathOf("rotated.obj"), reference.topology), moved);
  // A reversed triangle, or one listed twice (in place of another), is not.
  Faces reversed = same;
  reversed.row(4) = Eigen::RowVector3i(same(4, 2), same(4, 1), same(4, 0)).eval();
  WriteMesh(PathOf("reversed.obj"), moved, reversed);
  EXPECT_EQ(error(PathOf("reversed.obj")),
            PathOf("reversed.obj") + ": face 4 " + "(" + std::to_string(reversed(4, 0)) + ", " +
                std::to_string(reversed(4, 1)) + ", " + std::to_string(reversed(4, 2)) +
                ") has the opposite orientation of the reference mesh's triangle");
  Faces repeated = grid.faces;
  repeated.row(7) = grid.faces.row(2);
  WriteMesh(PathOf("repeated.obj"), moved, repeated);
  EXPECT_EQ(error(PathOf("repeated.obj")).find(PathOf("repeated.obj") + ": face 7 "), 0u)
      << error(PathOf("repeated.obj"));

  const TriangleMesh smaller = Grid(2, 2);
  WriteMesh(PathOf("smaller.ply"), smaller.vertices, smaller.faces);
  EXPECT_EQ(error(PathOf("smaller.ply")),
            PathOf("smaller.ply") + ": has 9 vertices but the reference mesh has 12");

  WriteMesh(PathOf("fewer_faces.ply"), grid.vertices, grid.faces.topRows(10));
  EXPECT_EQ(error(PathOf("fewer_faces.ply")),
            PathOf("fewer_faces.ply") + ": has 10 faces but the reference mesh has 12");
}

}  // namespace
}  // namespace shellspace

// Every input that scripts/fuzz.sh ever found crashing, leaking or hanging a reader
// (tests/data/fuzz_regressions/, committed) now reads cleanly: a mesh or a
// shellspace::Error, nothing else, and the topology check behaves the same way.
TEST(MeshIoFuzzRegressions, EveryCommittedInputFailsCleanlyOrReads) {
  const std::filesystem::path folder = shellspace::testing::DataPath("../tests/data/fuzz_regressions");
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    const std::string path = entry.path().string();
    const std::string extension = shellspace::MeshExtension(path);
    if (extension != "obj" && extension != "ply") continue;
    ++count;
    SCOPED_TRACE(path);
    try {
      const shellspace::MeshData mesh = shellspace::ReadMesh(path);
      EXPECT_TRUE(mesh.vertices.allFinite());
      try {
        shellspace::Topology::FromFaces(mesh.faces, static_cast<int>(mesh.vertices.rows()));
      } catch (const shellspace::Error&) {
      }
    } catch (const shellspace::Error& error) {
      EXPECT_NE(std::string(error.what()).find(path), std::string::npos) << error.what();
    }
  }
  if (count == 0) GTEST_SKIP() << "no fuzzer findings committed in " << folder;
}
