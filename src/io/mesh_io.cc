// shellspace/mesh_io.cc
//
// OBJ and PLY reading, and writing on top of CGAL's polygon-soup I/O.
//
// Reading streams the file (io/file_io.h's checked InputFile) through one buffer in
// two passes: the first checks every value and index and counts vertices and
// triangles, the second stores straight into the Positions and Faces it returns. So
// the memory a read needs is the mesh's, whatever the file holds, and a bad file is
// refused before anything large is allocated. The readers accept what CGAL 5.5's
// readers read correctly and refuse what those misread:
//
// PLY: CGAL trusts the header. It fills a missing x/y/z with 0, dereferences null
// when x/y/z is not float/double, misaligns every later value after a property
// type it does not know, resizes a face to whatever length a list claims (one bad
// 32-bit length is a multi-gigabyte allocation), and loops over an element count
// without looking at the file size. Here element counts are checked against the
// file size first, and every list length against the bytes left.
//
// OBJ: CGAL stops reading a face line at the first malformed token and keeps the
// indices before it, reads "f 1 2 3.5" as (1, 2, 3), treats index 0 as relative,
// reads tab-separated faces as one vertex, misses an index one past the end, and
// rejects polylines ('l'); it also skips from an index to the next ' ' only, so an
// index after a '\v', '\f' or '\r' is lost. Here every face token must be a whole
// index, all white space separates tokens and 'l' lines are ignored (with a note); the
// statements CGAL ignores are ignored, any other is an error.
//
// Writing checks the mesh (face sizes, index ranges, finite coordinates) and prints
// nothing: every CGAL call passes verbose(false).
#include "shellspace/mesh_io.h"

#include <CGAL/IO/OBJ.h>
#include <CGAL/IO/PLY.h>
#include <CGAL/Simple_cartesian.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <streambuf>
#include <string>
#include <string_view>
#include <system_error>
#include <type_traits>
#include <vector>

#include "io/file_io.h"

namespace shellspace {

std::string MeshExtension(const std::string& path) {
  std::string extension = std::filesystem::path(path).extension().string();
  if (!extension.empty()) extension.erase(0, 1);  // the dot
  for (char& c : extension) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return extension;
}

namespace {

namespace fs = std::filesystem;

using Point = CGAL::Simple_cartesian<double>::Point_3;
using Polygon = std::vector<std::size_t>;

struct PolygonSoup {
  std::vector<Point> points;
  std::vector<Polygon> polygons;
};

// Internal errors carry no path; ReadMesh and WriteMesh prefix it once.
[[noreturn]] void Fail(const std::string& message) { throw Error(message); }

// ---------------------------------------------------------------------------
// Text helpers shared by the OBJ and PLY checks.

// The whitespace that operator>> (CGAL's ASCII readers) skips.
bool IsSpace(char c) { return std::isspace(static_cast<unsigned char>(c)) != 0; }

// Whitespace-separated tokens of a text, from a start offset.
class Tokenizer {
 public:
  explicit Tokenizer(std::string_view text, std::size_t pos = 0) : text_(text), pos_(pos) {}

  // The next token, or "" at the end of the text.
  std::string_view Next() {
    while (pos_ < text_.size() && IsSpace(text_[pos_])) ++pos_;
    const std::size_t begin = pos_;
    while (pos_ < text_.size() && !IsSpace(text_[pos_])) ++pos_;
    return text_.substr(begin, pos_ - begin);
  }

 private:
  std::string_view text_;
  std::size_t pos_;
};

std::string Quoted(std::string_view token) {
  constexpr std::size_t kMaxShown = 40;  // binary garbage must not flood the message
  std::string shown(token.substr(0, kMaxShown));
  for (char& c : shown) {
    if (!std::isprint(static_cast<unsigned char>(c))) c = '?';
  }
  return "'" + shown + (token.size() > kMaxShown ? "...'" : "'");
}

// Parses all of `token` as an integer, with an optional leading '+' as operator>>.
bool ParseInteger(std::string_view token, long long* value) {
  if (token.size() > 1 && token[0] == '+') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  return ec == std::errc() && ptr == end && !token.empty();
}

// Parses all of `token` as a decimal floating-point number (T = float or double).
// Overflow yields +-inf and underflow 0 or a subnormal, as strtod does; callers
// reject non-finite values since operator>> (and so CGAL) cannot read them.
template <typename T>
bool ParseReal(std::string_view token, T* value) {
  if (token.size() > 1 && token[0] == '+') token.remove_prefix(1);
  const char* end = token.data() + token.size();
  const auto [ptr, ec] = std::from_chars(token.data(), end, *value);
  if (ptr != end || token.empty()) return false;
  if (ec == std::errc::result_out_of_range) {
    // from_chars leaves *value untouched here; strtod says which way it went.
    const std::string text(token);
    if constexpr (std::is_same_v<T, float>) {
      *value = std::strtof(text.c_str(), nullptr);
    } else {
      *value = std::strtod(text.c_str(), nullptr);
    }
    return true;
  }
  return ec == std::errc();
}

const char* AxisName(int axis) { return axis == 0 ? "x" : axis == 1 ? "y" : "z"; }

std::string NonFiniteCoordinate(long long vertex, int axis, const std::string& value) {
  return "vertex " + std::to_string(vertex) + " has a non-finite coordinate (" + AxisName(axis) + " = " +
         value + ")";
}

std::string FormatDouble(double value) {
  std::ostringstream out;
  out << value;
  return out.str();
}

// ---------------------------------------------------------------------------
// Checks shared by reading and writing.

// The checks every mesh passes on its way in or out: vertices and faces exist,
// faces have 3 or more vertices, and indices are in range.
void CheckSoup(const PolygonSoup& soup) {
  if (soup.points.empty()) Fail("mesh has no vertices");
  if (soup.polygons.empty()) Fail("mesh has no faces");
  if (soup.points.size() > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    Fail("too many vertices (" + std::to_string(soup.points.size()) + ")");
  }
  const std::string range = "[0, " + std::to_string(soup.points.size()) + ")";
  for (std::size_t f = 0; f < soup.polygons.size(); ++f) {
    const Polygon& polygon = soup.polygons[f];
    if (polygon.size() < 3) {
      Fail("face " + std::to_string(f) + " has only " + std::to_string(polygon.size()) + " vertices");
    }
    for (const std::size_t index : polygon) {
      // Negative indices arrive wrapped around; print them as they were written.
      if (index >= soup.points.size()) {
        Fail("face " + std::to_string(f) + " has vertex index " +
             std::to_string(static_cast<long long>(index)) + " out of range " + range);
      }
    }
  }
}

void CheckFinite(const Positions& vertices) {
  for (Eigen::Index v = 0; v < vertices.rows(); ++v) {
    for (int axis = 0; axis < 3; ++axis) {
      if (!std::isfinite(vertices(v, axis))) {
        Fail(NonFiniteCoordinate(v, axis, FormatDouble(vertices(v, axis))));
      }
    }
  }
}

// ---------------------------------------------------------------------------
// Streaming input: the file through one fixed buffer.

// Tokens (numbers, OBJ keywords and indices) longer than the buffer are refused
// rather than buffered; PLY header lines longer than kMaxHeaderLine likewise.
constexpr std::size_t kBufferSize = std::size_t{1} << 20;
constexpr std::size_t kMaxHeaderLine = std::size_t{1} << 16;

// The bytes of an InputFile through a buffer of kBufferSize. A view it returns stays
// valid until the next call that reads.
class ByteReader {
 public:
  // The buffer is left uninitialized: a small file touches only the pages it fills.
  explicit ByteReader(internal::InputFile* file) : file_(file), buffer_(new char[kBufferSize]) {}

  void Rewind() {
    file_->Rewind();
    begin_ = end_ = 0;
    offset_ = 0;
  }
  // The file offset of the next byte, and the file's size.
  std::uint64_t offset() const { return offset_; }
  std::uint64_t size() const { return file_->size(); }
  std::uint64_t left() const { return size() - std::min(offset_, size()); }
  bool AtEnd() { return Ensure(1) == 0; }

  // Skips white space (not '\n' unless `across_lines`), then returns the token up to
  // the next white space: "" at the end of the file, or of the line.
  std::string_view Token(bool across_lines) {
    for (;;) {
      while (begin_ < end_ && IsSpace(buffer_[begin_]) && (across_lines || buffer_[begin_] != '\n')) Consume(1);
      if (begin_ < end_ || Ensure(1) == 0) break;
    }
    if (begin_ == end_ || IsSpace(buffer_[begin_])) return {};
    std::size_t length = 1;
    for (;;) {
      while (begin_ + length < end_ && !IsSpace(buffer_[begin_ + length])) ++length;
      if (begin_ + length < end_) break;
      if (length >= kBufferSize) {
        Fail("a token of more than " + std::to_string(kBufferSize) + " bytes at byte " + std::to_string(offset_));
      }
      if (Ensure(length + 1) <= length) break;  // the file ends with the token
    }
    const std::string_view token(buffer_.get() + begin_, length);
    Consume(length);
    return token;
  }

  // Consumes the rest of the line and its '\n'.
  void SkipLine() {
    while (Ensure(1) > 0) {
      const void* newline = std::memchr(buffer_.get() + begin_, '\n', end_ - begin_);
      if (newline != nullptr) {
        Consume(static_cast<const char*>(newline) - (buffer_.get() + begin_) + 1);
        return;
      }
      Consume(end_ - begin_);
    }
  }

  // The next line without its '\n'; false at the end of the file. A line longer than
  // `max_length` sets *too_long (and is cut there).
  bool Line(std::string* line, std::size_t max_length, bool* too_long) {
    line->clear();
    *too_long = false;
    if (Ensure(1) == 0) return false;
    while (Ensure(1) > 0) {
      const std::size_t available = end_ - begin_;
      const char* start = buffer_.get() + begin_;
      const void* newline = std::memchr(start, '\n', available);
      const std::size_t take = newline ? static_cast<const char*>(newline) - start : available;
      if (line->size() + take > max_length) {
        line->append(start, max_length - line->size());
        *too_long = true;
        return true;
      }
      line->append(start, take);
      Consume(take + (newline ? 1 : 0));
      if (newline) break;
    }
    return true;
  }

  // The next `n` bytes (n <= 8), consumed; nullptr if fewer are left.
  const char* Bytes(std::size_t n) {
    if (Ensure(n) < n) return nullptr;
    const char* bytes = buffer_.get() + begin_;
    Consume(n);
    return bytes;
  }

  // Skips `n` bytes; false if fewer are left.
  bool Skip(std::uint64_t n) {
    while (n > 0) {
      const std::size_t available = Ensure(1);
      if (available == 0) return false;
      const std::size_t step = static_cast<std::size_t>(std::min<std::uint64_t>(n, available));
      Consume(step);
      n -= step;
    }
    return true;
  }

 private:
  // Makes min(n, bytes left) bytes available at begin_; returns how many are.
  std::size_t Ensure(std::size_t n) {
    if (end_ - begin_ >= n) return end_ - begin_;
    std::memmove(buffer_.get(), buffer_.get() + begin_, end_ - begin_);
    end_ -= begin_;
    begin_ = 0;
    while (end_ < n) {
      const std::size_t got = file_->Read(buffer_.get() + end_, kBufferSize - end_);
      if (got == 0) break;
      end_ += got;
    }
    return end_;
  }
  void Consume(std::size_t n) {
    begin_ += n;
    offset_ += n;
  }

  internal::InputFile* file_;
  std::unique_ptr<char[]> buffer_;
  std::size_t begin_ = 0, end_ = 0;
  std::uint64_t offset_ = 0;
};

// ---------------------------------------------------------------------------
// What the passes over a file share.

[[noreturn]] void FailChanged() { Fail("the file changed while it was being read"); }

[[noreturn]] void FailOutOfRange(long long face, long long index, long long num_vertices) {
  Fail("face " + std::to_string(face) + " has vertex index " + std::to_string(index) + " out of range [0, " +
       std::to_string(num_vertices) + ")");
}

void CheckVertexCount(std::uint64_t vertices) {
  if (vertices > static_cast<std::uint64_t>(std::numeric_limits<int>::max())) {
    Fail("too many vertices (" + std::to_string(vertices) + ")");
  }
}

// Counts of a pass; the storing pass must see what the first one did.
struct PassCounts {
  std::uint64_t vertices = 0, faces = 0, triangles = 0;
  std::uint64_t polygons = 0;  // faces with more than 3 vertices
  bool operator==(const PassCounts& o) const {
    return vertices == o.vertices && faces == o.faces && triangles == o.triangles && polygons == o.polygons;
  }
};

// The fan (c0, c1, c2), (c0, c2, c3), ... of one face, written into `mesh` (if any)
// as the corners arrive.
class FaceFan {
 public:
  FaceFan(MeshData* mesh, std::uint64_t first_triangle) : mesh_(mesh), next_(first_triangle) {}
  void Add(int corner) {
    if (mesh_ != nullptr && corners_ >= 2) {
      if (next_ >= static_cast<std::uint64_t>(mesh_->faces.rows())) FailChanged();
      mesh_->faces.row(static_cast<Eigen::Index>(next_)) << first_, previous_, corner;
    }
    if (corners_ >= 2) ++next_;
    if (corners_ == 0) first_ = corner;
    previous_ = corner;
    ++corners_;
  }
  // Checks the face's size and adds it to the counts.
  void Finish(PassCounts* counts) const {
    if (corners_ < 3) {
      Fail("face " + std::to_string(counts->faces) + " has only " + std::to_string(corners_) + " vertices");
    }
    ++counts->faces;
    counts->triangles += corners_ - 2;
    if (corners_ > 3) ++counts->polygons;
  }

 private:
  MeshData* mesh_;
  std::uint64_t next_;
  std::uint64_t corners_ = 0;
  int first_ = 0, previous_ = 0;
};

void MarkUsed(std::vector<bool>* used, long long index) {
  if (used != nullptr && static_cast<std::size_t>(index) < used->size()) (*used)[index] = true;
}

void CheckAllUsed(const std::vector<bool>& used) {
  const auto unused = std::find(used.begin(), used.end(), false);
  if (unused != used.end()) {
    Fail("vertex " + std::to_string(unused - used.begin()) + " is not used by any face");
  }
}

// The mesh the storing pass fills, or an Error if there is not enough memory for it.
MeshData AllocateMesh(const PassCounts& counts) {
  MeshData mesh;
  try {
    mesh.vertices.resize(static_cast<Eigen::Index>(counts.vertices), 3);
    mesh.faces.resize(static_cast<Eigen::Index>(counts.triangles), 3);
  } catch (const std::bad_alloc&) {
    Fail("not enough memory for its " + std::to_string(counts.vertices) + " vertices and " +
         std::to_string(counts.triangles) + " triangles");
  }
  return mesh;
}

void AddTriangulationNote(const PassCounts& counts, MeshData* mesh) {
  if (counts.polygons == 0) return;
  mesh->notes.push_back("triangulated " + std::to_string(counts.polygons) +
                        " polygons with more than 3 vertices into " +
                        std::to_string(counts.triangles - (counts.faces - counts.polygons)) + " triangles");
}

// ---------------------------------------------------------------------------
// PLY header.

struct PlyType {
  const char* name;   // as CGAL spells it
  const char* alias;  // the sized name CGAL also accepts
  int size;           // bytes in binary files
  bool is_real;
  long long min, max;  // range of the integer types
};

constexpr PlyType kPlyTypes[] = {
    {"char", "int8", 1, false, -128, 127},
    {"uchar", "uint8", 1, false, 0, 255},
    {"short", "int16", 2, false, -32768, 32767},
    {"ushort", "uint16", 2, false, 0, 65535},
    {"int", "int32", 4, false, -2147483648LL, 2147483647LL},
    {"uint", "uint32", 4, false, 0, 4294967295LL},
    {"float", "float32", 4, true, 0, 0},
    {"double", "float64", 8, true, 0, 0},
};

const PlyType* FindPlyType(std::string_view name) {
  for (const PlyType& type : kPlyTypes) {
    if (name == type.name || name == type.alias) return &type;
  }
  return nullptr;
}

bool IsPlyInt32(const PlyType* type) { return type != nullptr && !type->is_real && type->size == 4; }

struct PlyProperty {
  std::string name;
  const PlyType* type = nullptr;        // of the value, or of each list entry
  const PlyType* count_type = nullptr;  // of the list length; nullptr for a scalar
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;

  const PlyProperty* Find(std::string_view property_name) const {
    for (const PlyProperty& property : properties) {
      if (property.name == property_name) return &property;  // CGAL also takes the first
    }
    return nullptr;
  }
  // The element names CGAL reads vertices and faces from.
  bool IsVertex() const { return name == "vertex" || name == "vertices"; }
  bool IsFace() const { return name == "face" || name == "faces"; }
};

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  std::size_t body_begin = 0;  // first byte after the end_header line
};

[[noreturn]] void FailHeader(int line_number, const std::string& message) {
  Fail("PLY header line " + std::to_string(line_number) + ": " + message);
}

PlyProperty ParsePlyProperty(Tokenizer* tokens, int line_number) {
  PlyProperty property;
  std::string_view type_name = tokens->Next();
  if (type_name == "list") {
    const std::string_view count_name = tokens->Next();
    property.count_type = FindPlyType(count_name);
    if (property.count_type == nullptr || property.count_type->is_real) {
      FailHeader(line_number, "list length type " + Quoted(count_name) + " is not an integer type");
    }
    type_name = tokens->Next();
  }
  property.type = FindPlyType(type_name);
  if (property.type == nullptr) FailHeader(line_number, "unsupported property type " + Quoted(type_name));
  property.name = std::string(tokens->Next());
  if (property.name.empty()) FailHeader(line_number, "property without a name");
  return property;
}

PlyHeader ParsePlyHeader(ByteReader* in) {
  PlyHeader header;
  std::string text;
  bool too_long = false;
  for (int line_number = 1; in->Line(&text, kMaxHeaderLine, &too_long); ++line_number) {
    if (too_long && line_number > 1) {
      FailHeader(line_number, "longer than " + std::to_string(kMaxHeaderLine) + " bytes");
    }
    Tokenizer tokens(text);
    const std::string_view keyword = tokens.Next();
    if (line_number == 1) {
      if (keyword != "ply" || too_long) Fail("not a PLY file (it does not start with a 'ply' line)");
    } else if (line_number == 2) {
      const std::string_view format = tokens.Next();
      if (keyword != "format" || tokens.Next().empty()) {
        FailHeader(2, "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
      }
      if (format == "ascii") {
        header.format = PlyFormat::kAscii;
      } else if (format == "binary_little_endian") {
        header.format = PlyFormat::kBinaryLittleEndian;
      } else if (format == "binary_big_endian") {
        header.format = PlyFormat::kBinaryBigEndian;
      } else {
        FailHeader(2, "unknown format " + Quoted(format));
      }
    } else if (keyword == "comment" || keyword == "obj_info") {
      continue;
    } else if (keyword == "element") {
      PlyElement element;
      element.name = std::string(tokens.Next());
      const std::string_view count = tokens.Next();
      const char* count_end = count.data() + count.size();
      const auto [ptr, ec] = std::from_chars(count.data(), count_end, element.count);
      if (element.name.empty() || count.empty() || ec != std::errc() || ptr != count_end) {
        FailHeader(line_number, "expected 'element <name> <count>'");
      }
      header.elements.push_back(std::move(element));
    } else if (keyword == "property") {
      // CGAL would append to the last element of an empty list: undefined behavior.
      if (header.elements.empty()) FailHeader(line_number, "property before any element");
      header.elements.back().properties.push_back(ParsePlyProperty(&tokens, line_number));
    } else if (keyword == "end_header") {
      header.body_begin = in->offset();
      return header;
    } else if (keyword.empty()) {
      FailHeader(line_number, "empty line");  // CGAL rejects these too
    } else {
      FailHeader(line_number, "unknown keyword " + Quoted(keyword));
    }
  }
  Fail("truncated or malformed PLY header (no end_header line)");
}

// Rejects element counts that the bytes after the header cannot hold, before any
// per-item loop runs: an 11-byte body must not mean 10^11 iterations.
void CheckPlyCounts(const PlyHeader& header, std::size_t data_size) {
  const bool ascii = header.format == PlyFormat::kAscii;
  // Every ASCII value takes a character and a separator, except the very last.
  std::uint64_t remaining = data_size - header.body_begin + (ascii ? 1 : 0);
  for (const PlyElement& element : header.elements) {
    std::uint64_t min_item_bytes = 0;
    for (const PlyProperty& property : element.properties) {
      min_item_bytes += ascii ? 2 : (property.count_type ? property.count_type : property.type)->size;
    }
    min_item_bytes = std::max<std::uint64_t>(min_item_bytes, 1);
    if (element.count > remaining / min_item_bytes) {
      Fail("PLY header declares " + std::to_string(element.count) + " " + element.name +
           " items but the file has only " + std::to_string(data_size - header.body_begin) +
           " bytes of data (truncated file or corrupt header)");
    }
    remaining -= element.count * min_item_bytes;
  }
}

// Rejects headers that CGAL's reader would misread or crash on.
void CheckPlyHeaderForCgal(const PlyHeader& header) {
  for (const PlyElement& element : header.elements) {
    if (element.IsVertex()) {
      for (int axis = 0; axis < 3; ++axis) {
        const PlyProperty* p = element.Find(AxisName(axis));
        if (p == nullptr) Fail(std::string("PLY vertex property '") + AxisName(axis) + "' is missing");
        if (p->count_type != nullptr || !p->type->is_real) {
          Fail(std::string("PLY vertex property '") + AxisName(axis) + "' has type " +
               (p->count_type ? "list" : p->type->name) + "; only float and double are supported");
        }
      }
    } else if (element.IsFace()) {
      bool found = false;
      for (const char* name : {"vertex_indices", "vertex_index"}) {
        const PlyProperty* p = element.Find(name);
        found = found || (p != nullptr && p->count_type != nullptr && IsPlyInt32(p->type));
      }
      if (!found) {
        Fail("PLY face element has no 'vertex_indices' (or 'vertex_index') list of int or uint");
      }
    } else if (element.name == "halfedge") {
      // CGAL reads these two as uint whatever their declared type.
      for (const char* name : {"source", "target"}) {
        const PlyProperty* p = element.Find(name);
        if (p != nullptr && (p->count_type != nullptr || p->type != FindPlyType("uint"))) {
          Fail(std::string("PLY halfedge property '") + name + "' must be a uint");
        }
      }
    }
  }
}

// ---------------------------------------------------------------------------
// PLY body: every value is checked as CGAL's operator>> (ASCII) would read it, and
// what shellspace keeps (x, y, z of the vertex elements, the index lists of the face
// elements, in the order CGAL reads them) is stored by the last pass.

std::string ItemName(const PlyElement& element, std::uint64_t item) {
  return element.name + " " + std::to_string(item);
}

[[noreturn]] void FailTruncated(const PlyElement& element, std::uint64_t item) {
  Fail("truncated PLY data: the file ends in " + ItemName(element, item) + " of " +
       std::to_string(element.count));
}

[[noreturn]] void FailMalformed(const PlyElement& element, std::uint64_t item, const PlyProperty& property,
                                const std::string& problem) {
  Fail("malformed PLY data: " + ItemName(element, item) + ", property '" + property.name + "': " + problem);
}

// One PLY value: `real` for float and double, `integer` for the integer types.
struct PlyValue {
  double real = 0;
  long long integer = 0;
};

// One ASCII value of `type`, as CGAL's operator>> will read it.
PlyValue ReadAsciiValue(const PlyElement& element, std::uint64_t item, const PlyProperty& property,
                        const PlyType& type, std::string_view token) {
  if (token.empty()) FailTruncated(element, item);
  PlyValue value;
  bool finite = true;
  if (type.is_real) {
    float value32 = 0;
    const bool ok = type.size == 8 ? ParseReal(token, &value.real) : ParseReal(token, &value32);
    if (!ok) FailMalformed(element, item, property, Quoted(token) + " is not a number");
    if (type.size == 4) value.real = value32;  // CGAL reads a float, then widens it
    finite = std::isfinite(value.real);
  } else {
    if (!ParseInteger(token, &value.integer)) {
      FailMalformed(element, item, property, Quoted(token) + " is not an integer");
    }
    if (value.integer < type.min || value.integer > type.max) {
      FailMalformed(element, item, property, Quoted(token) + " is out of range for " + type.name);
    }
  }
  if (finite) return value;
  if (element.IsVertex() && property.count_type == nullptr) {
    for (int axis = 0; axis < 3; ++axis) {
      if (property.name == AxisName(axis)) Fail(NonFiniteCoordinate(item, axis, std::string(token)));
    }
  }
  FailMalformed(element, item, property, Quoted(token) + " is not finite (unreadable in ASCII PLY)");
}

// An integer of PLY type `type` stored at `bytes` in the file's byte order.
long long ReadBinaryInteger(const char* bytes, const PlyType& type, bool big_endian) {
  std::uint64_t value = 0;
  for (int b = 0; b < type.size; ++b) {
    const int shift = 8 * (big_endian ? type.size - 1 - b : b);
    value |= std::uint64_t{static_cast<unsigned char>(bytes[b])} << shift;
  }
  const int bits = 8 * type.size;
  if (type.min < 0 && (value >> (bits - 1)) != 0) return static_cast<long long>(value) - (1LL << bits);
  return static_cast<long long>(value);
}

bool HostIsBigEndian() {
  const std::uint16_t one = 1;
  unsigned char first = 0;
  std::memcpy(&first, &one, 1);
  return first == 0;
}

// A float or double stored at `bytes` in the file's byte order, widened to double.
double ReadBinaryReal(const char* bytes, const PlyType& type, bool big_endian) {
  char raw[8];
  std::memcpy(raw, bytes, type.size);
  if (big_endian != HostIsBigEndian()) std::reverse(raw, raw + type.size);
  if (type.size == 8) {
    double value;
    std::memcpy(&value, raw, 8);
    return value;
  }
  float value;
  std::memcpy(&value, raw, 4);
  return value;
}

// The face element's index list that CGAL reads: vertex_indices, else vertex_index.
const PlyProperty* FaceIndices(const PlyElement& element) {
  for (const char* name : {"vertex_indices", "vertex_index"}) {
    const PlyProperty* p = element.Find(name);
    if (p != nullptr && p->count_type != nullptr && IsPlyInt32(p->type)) return p;
  }
  return nullptr;
}

// One pass over the body of a PLY file with `num_vertices` vertices in all (checked
// by CheckPlyCounts): checks every value and index, marks the used vertices in
// `used` (if not null) and stores the mesh into `mesh` (if not null, sized by an
// earlier pass). Sets *trailing_data when bytes follow the last element.
PassCounts PlyPass(const PlyHeader& header, ByteReader* in, std::uint64_t num_vertices, std::vector<bool>* used,
                   MeshData* mesh, bool* trailing_data) {
  const bool ascii = header.format == PlyFormat::kAscii;
  const bool big_endian = header.format == PlyFormat::kBinaryBigEndian;
  // The next value of `type`, checked.
  const auto value = [&](const PlyElement& element, std::uint64_t item, const PlyProperty& property,
                         const PlyType& type) {
    if (ascii) return ReadAsciiValue(element, item, property, type, in->Token(true));
    const char* bytes = in->Bytes(static_cast<std::size_t>(type.size));
    if (bytes == nullptr) FailTruncated(element, item);
    PlyValue v;
    if (type.is_real) {
      v.real = ReadBinaryReal(bytes, type, big_endian);
    } else {
      v.integer = ReadBinaryInteger(bytes, type, big_endian);
    }
    return v;
  };
  PassCounts counts;
  for (const PlyElement& element : header.elements) {
    const bool is_vertex = element.IsVertex();
    const PlyProperty* indices = element.IsFace() ? FaceIndices(element) : nullptr;
    const bool lists = std::any_of(element.properties.begin(), element.properties.end(),
                                   [](const PlyProperty& p) { return p.count_type != nullptr; });
    if (!ascii && !is_vertex && indices == nullptr && !lists) {  // nothing to keep: skip it whole
      std::uint64_t item_bytes = 0;
      for (const PlyProperty& property : element.properties) item_bytes += property.type->size;
      if (item_bytes > 0 && element.count > in->left() / item_bytes) FailTruncated(element, in->left() / item_bytes);
      in->Skip(element.count * item_bytes);
      continue;
    }
    const PlyProperty* axes[3] = {nullptr, nullptr, nullptr};
    if (is_vertex) {
      for (int axis = 0; axis < 3; ++axis) axes[axis] = element.Find(AxisName(axis));
    }
    for (std::uint64_t item = 0; item < element.count; ++item) {
      double xyz[3] = {0, 0, 0};
      FaceFan fan(mesh, counts.triangles);
      for (const PlyProperty& property : element.properties) {
        if (property.count_type == nullptr) {
          const PlyValue v = value(element, item, property, *property.type);
          for (int axis = 0; axis < 3; ++axis) {
            if (&property == axes[axis]) xyz[axis] = v.real;
          }
          continue;
        }
        const long long length = value(element, item, property, *property.count_type).integer;
        if (length < 0) FailMalformed(element, item, property, "negative list length " + std::to_string(length));
        // The check that keeps a corrupt length from meaning billions of iterations.
        if (!ascii && static_cast<std::uint64_t>(length) > in->left() / property.type->size) {
          FailTruncated(element, item);
        }
        for (long long entry = 0; entry < length; ++entry) {
          const long long index = value(element, item, property, *property.type).integer;
          if (&property != indices) continue;
          if (index < 0 || static_cast<std::uint64_t>(index) >= num_vertices) {
            FailOutOfRange(static_cast<long long>(counts.faces), index, static_cast<long long>(num_vertices));
          }
          MarkUsed(used, index);
          fan.Add(static_cast<int>(index));
        }
      }
      if (is_vertex) {
        for (int axis = 0; axis < 3; ++axis) {
          if (!std::isfinite(xyz[axis])) {
            Fail(NonFiniteCoordinate(static_cast<long long>(counts.vertices), axis, FormatDouble(xyz[axis])));
          }
        }
        if (mesh != nullptr) {
          if (counts.vertices >= static_cast<std::uint64_t>(mesh->vertices.rows())) FailChanged();
          mesh->vertices.row(static_cast<Eigen::Index>(counts.vertices)) << xyz[0], xyz[1], xyz[2];
        }
        ++counts.vertices;
      }
      if (indices != nullptr) fan.Finish(&counts);
    }
  }
  *trailing_data = ascii ? !in->Token(true).empty() : in->left() > 0;
  return counts;
}

MeshData ReadPly(ByteReader* in, const ReadMeshOptions& options) {
  const PlyHeader header = ParsePlyHeader(in);
  CheckPlyCounts(header, in->size());
  CheckPlyHeaderForCgal(header);
  std::uint64_t num_vertices = 0;
  for (const PlyElement& element : header.elements) {
    if (element.IsVertex()) num_vertices += element.count;  // no overflow: CheckPlyCounts bounds the sum
  }
  CheckVertexCount(num_vertices);
  if (num_vertices == 0) Fail("mesh has no vertices");
  std::vector<bool> used(options.require_all_vertices_used ? num_vertices : 0, false);
  bool trailing_data = false;
  const PassCounts counts =
      PlyPass(header, in, num_vertices, options.require_all_vertices_used ? &used : nullptr, nullptr, &trailing_data);
  if (counts.faces == 0) Fail("mesh has no faces");
  if (options.require_all_vertices_used) CheckAllUsed(used);

  MeshData mesh = AllocateMesh(counts);
  in->Rewind();
  ParsePlyHeader(in);
  if (!(PlyPass(header, in, num_vertices, nullptr, &mesh, &trailing_data) == counts)) FailChanged();
  if (trailing_data) mesh.notes.push_back("ignored data after the last PLY element");
  AddTriangulationNote(counts, &mesh);
  return mesh;
}

// ---------------------------------------------------------------------------
// OBJ: the statements CGAL's reader knows, read as it reads them (see the file
// comment for where it goes wrong and what is done instead).

// Statements CGAL accepts and ignores.
bool IsIgnoredObjStatement(std::string_view s) {
  static constexpr std::string_view kIgnored[] = {
      "vt", "vn", "vp", "bevel", "lod", "ctech", "c_interp", "usemap", "usemtl", "stech", "d_interp", "mtllib",
      "shadow_obj", "trace_obj", "o", "g", "s", "p", "cstype", "deg", "step", "bmat", "con", "curv", "curv2",
      "surf", "parm", "trim", "hole", "scrv", "sp", "end", "surf_1", "q0_1", "q1_1", "curv2d_1", "surf_2", "q0_2",
      "q1_2", "curv2d_2", "bsp", "bzp", "cdc", "cdp", "res"};
  return std::find(std::begin(kIgnored), std::end(kIgnored), s) != std::end(kIgnored);
}

void ReadObjVertex(ByteReader* in, std::uint64_t vertex, int line_number, double* xyz) {
  const auto where = [line_number]() { return " (line " + std::to_string(line_number) + ")"; };
  for (int axis = 0; axis < 3; ++axis) {
    const std::string_view token = in->Token(false);
    if (token.empty()) Fail("vertex " + std::to_string(vertex) + " has fewer than 3 coordinates" + where());
    if (!ParseReal(token, &xyz[axis])) {
      Fail("vertex " + std::to_string(vertex) + " has a malformed coordinate " + Quoted(token) + where());
    }
    if (!std::isfinite(xyz[axis])) {
      Fail(NonFiniteCoordinate(static_cast<long long>(vertex), axis, std::string(token)) + where());
    }
  }
}

// The vertex number of a face corner "v", "v/vt", "v//vn", "v/vt/vn": nonzero,
// possibly negative (relative).
long long ObjCorner(std::string_view token, int line_number) {
  const std::size_t slash = std::min(token.find('/'), token.size());
  long long index = 0;
  const bool valid = ParseInteger(token.substr(0, slash), &index) && index != 0 &&
                     std::abs(index) <= std::numeric_limits<int>::max() &&
                     token.find_first_not_of("0123456789-/", slash) == std::string_view::npos;
  if (!valid) {
    Fail("line " + std::to_string(line_number) + ": invalid face vertex " + Quoted(token) +
         " (OBJ indices are nonzero integers, negative ones relative)");
  }
  return index;
}

struct ObjPassResult {
  PassCounts counts;
  bool forward = false;  // a face refers to a vertex further down the file
  int polylines = 0;
};

// One pass over an OBJ file. `num_vertices` < 0: the first pass, which counts the
// vertices (indices beyond them are forward references, checked by a later pass);
// else every index is checked against it. Marks used vertices in `used` (the first
// pass grows it, one entry per vertex) and stores into `mesh` (sized by the first
// pass), each if not null.
ObjPassResult ObjPass(ByteReader* in, long long num_vertices, std::vector<bool>* used, MeshData* mesh) {
  ObjPassResult result;
  PassCounts& counts = result.counts;
  for (int line_number = 1; !in->AtEnd(); ++line_number, in->SkipLine()) {
    const std::string_view keyword = in->Token(false);
    if (keyword.empty()) continue;
    if (keyword == "v") {
      double xyz[3];
      ReadObjVertex(in, counts.vertices, line_number, xyz);
      if (mesh != nullptr) {
        if (counts.vertices >= static_cast<std::uint64_t>(mesh->vertices.rows())) FailChanged();
        mesh->vertices.row(static_cast<Eigen::Index>(counts.vertices)) << xyz[0], xyz[1], xyz[2];
      }
      if (num_vertices < 0 && used != nullptr) used->push_back(false);
      CheckVertexCount(++counts.vertices);
    } else if (keyword == "f") {
      FaceFan fan(mesh, counts.triangles);
      for (std::string_view token = in->Token(false); !token.empty() && token[0] != '#'; token = in->Token(false)) {
        const long long written = ObjCorner(token, line_number);
        const long long so_far = static_cast<long long>(counts.vertices);
        const long long index = written > 0 ? written - 1 : so_far + written;
        if (index < 0) FailOutOfRange(static_cast<long long>(counts.faces), index, so_far);
        if (num_vertices >= 0 && index >= num_vertices) {
          FailOutOfRange(static_cast<long long>(counts.faces), index, num_vertices);
        }
        result.forward = result.forward || index >= so_far;
        MarkUsed(used, index);
        fan.Add(static_cast<int>(index));
      }
      fan.Finish(&counts);
    } else if (keyword == "l") {
      ++result.polylines;  // CGAL refuses polylines; a surface mesh has no use for them
    } else if (keyword[0] != '#' && !IsIgnoredObjStatement(keyword)) {
      Fail("line " + std::to_string(line_number) + ": unsupported OBJ statement " + Quoted(keyword));
    }
  }
  return result;
}

MeshData ReadObj(ByteReader* in, const ReadMeshOptions& options) {
  std::vector<bool> used;
  std::vector<bool>* marks = options.require_all_vertices_used ? &used : nullptr;
  const ObjPassResult first = ObjPass(in, -1, marks, nullptr);
  const PassCounts& counts = first.counts;
  if (counts.vertices == 0) Fail("mesh has no vertices");
  if (counts.faces == 0) Fail("mesh has no faces");
  const long long num_vertices = static_cast<long long>(counts.vertices);
  if (first.forward) {  // check the forward references (and mark them) before allocating
    in->Rewind();
    if (!(ObjPass(in, num_vertices, marks, nullptr).counts == counts)) FailChanged();
  }
  if (marks != nullptr) CheckAllUsed(used);

  MeshData mesh = AllocateMesh(counts);
  in->Rewind();
  if (!(ObjPass(in, num_vertices, nullptr, &mesh).counts == counts)) FailChanged();
  if (first.polylines > 0) {
    mesh.notes.push_back("ignored " + std::to_string(first.polylines) + " polyline ('l') statements");
  }
  AddTriangulationNote(counts, &mesh);
  return mesh;
}

// ---------------------------------------------------------------------------
// Conversion between soups and shellspace meshes.

PolygonSoup ToPolygonSoup(const Positions& vertices, const Faces& faces) {
  PolygonSoup soup;
  soup.points.reserve(static_cast<std::size_t>(vertices.rows()));
  for (Eigen::Index v = 0; v < vertices.rows(); ++v) {
    soup.points.emplace_back(vertices(v, 0), vertices(v, 1), vertices(v, 2));
  }
  soup.polygons.reserve(static_cast<std::size_t>(faces.rows()));
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    // A negative index wraps to a huge one, which CheckSoup rejects.
    soup.polygons.push_back({static_cast<std::size_t>(faces(f, 0)), static_cast<std::size_t>(faces(f, 1)),
                             static_cast<std::size_t>(faces(f, 2))});
  }
  return soup;
}

// ---------------------------------------------------------------------------
// Writing.

MeshFormat ResolveWriteFormat(const std::string& path, MeshFormat format) {
  if (format != MeshFormat::kFromExtension) return format;
  const std::string extension = MeshExtension(path);
  if (extension == "obj") return MeshFormat::kObj;
  if (extension == "ply") return MeshFormat::kPlyBinary;
  Fail("cannot tell the mesh format from the extension '" + extension + "' (use .obj or .ply)");
}

bool WriteSoup(std::ostream& out, const PolygonSoup& soup, MeshFormat format) {
  // 17 significant digits make every double read back bit for bit.
  const auto precision = CGAL::parameters::stream_precision(17);
  switch (format) {
    case MeshFormat::kObj:
      return CGAL::IO::write_OBJ(out, soup.points, soup.polygons, precision);
    case MeshFormat::kPlyAscii:
      CGAL::IO::set_mode(out, CGAL::IO::ASCII);
      return CGAL::IO::write_PLY(out, soup.points, soup.polygons, precision);
    case MeshFormat::kPlyBinary:
    case MeshFormat::kFromExtension:
      CGAL::IO::set_mode(out, CGAL::IO::BINARY);  // doubles in host (little-endian) order
      return CGAL::IO::write_PLY(out, soup.points, soup.polygons);
  }
  return false;
}

}  // namespace

MeshData ReadMesh(const std::string& path) { return ReadMesh(path, ReadMeshOptions()); }

MeshData ReadMesh(const std::string& path, const ReadMeshOptions& options) {
  const std::string extension = MeshExtension(path);
  if (extension != "obj" && extension != "ply") {
    throw internal::FileError(path, "unsupported mesh file extension '" + extension + "' (expected .obj or .ply)");
  }
  internal::InputFile file(path);  // its errors name the path
  try {
    if (file.size() == 0) Fail("empty file");
    ByteReader in(&file);
    return extension == "obj" ? ReadObj(&in, options) : ReadPly(&in, options);
  } catch (const Error& e) {
    // The file's own read errors already start with the path; the parsers' do not.
    const std::string message = e.what();
    if (message.rfind(path + ": ", 0) == 0) throw;
    throw internal::FileError(path, message);
  } catch (const std::bad_alloc&) {
    throw internal::FileError(path, "not enough memory to read it");
  }
}

void WriteMesh(const std::string& path, const Positions& vertices, const Faces& faces, MeshFormat format) {
  try {
    const MeshFormat resolved = ResolveWriteFormat(path, format);
    CheckFinite(vertices);
    const PolygonSoup soup = ToPolygonSoup(vertices, faces);
    CheckSoup(soup);
    internal::WriteFileAtomically(path, [&](std::ostream& out) { return WriteSoup(out, soup, resolved); });
  } catch (const Error& e) {
    throw internal::FileError(path, e.what());
  }
}

}  // namespace shellspace
