// shellspace/mesh_io.cc
//
// OBJ and PLY reading and writing on top of CGAL's polygon-soup I/O. CGAL parses
// and formats the numbers; this file adds what CGAL 5.5's readers leave out.
//
// PLY: CGAL trusts the header. It fills a missing x/y/z with 0, dereferences null
// when x/y/z is not float/double, misaligns every later value after a property
// type it does not know, resizes a face to whatever length a list claims (one bad
// 32-bit length is a multi-gigabyte allocation), and loops over an element count
// without looking at the file size. So the header is parsed and the body is walked
// here first (no allocation, O(file size)), and CGAL only sees files it can read.
//
// OBJ: CGAL stops reading a face line at the first malformed token and keeps the
// indices before it, reads "f 1 2 3.5" as (1, 2, 3), treats index 0 as relative,
// reads tab-separated faces as one vertex, misses an index one past the end, and
// rejects polylines ('l'). So 'v' and 'f' lines are checked here first, tabs become
// spaces and 'l' lines comments.
//
// Everything CGAL returns is then validated (face sizes, index ranges, finite
// coordinates) and polygons are fan-triangulated. CGAL prints nothing: every call
// passes verbose(false), and the stream overload of read_PLY defaults to verbose.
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
// Whole-file input and a stream over it for CGAL.

std::string ReadFileContents(const std::string& path) {
  std::error_code ec;
  const fs::file_status status = fs::status(path, ec);
  if (!fs::exists(status)) Fail("file does not exist");
  if (fs::is_directory(status)) Fail("is a directory, not a mesh file");
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(std::string("cannot open file for reading (") + std::strerror(errno) + ")");
  std::string data;
  char chunk[1 << 16];
  while (in.read(chunk, sizeof(chunk)) || in.gcount() > 0) data.append(chunk, in.gcount());
  if (in.bad()) Fail("error while reading the file");
  if (data.empty()) Fail("empty file");
  return data;
}

// A read-only streambuf over bytes already in memory: CGAL parses the buffer that
// was checked, without a copy, and the read position tells where CGAL stopped.
class MemoryBuffer : public std::streambuf {
 public:
  explicit MemoryBuffer(std::string& data) { setg(data.data(), data.data(), data.data() + data.size()); }
  std::size_t offset() const { return static_cast<std::size_t>(gptr() - eback()); }
};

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

PlyHeader ParsePlyHeader(std::string_view data) {
  PlyHeader header;
  std::size_t pos = 0;
  for (int line_number = 1; pos < data.size(); ++line_number) {
    std::size_t end = data.find('\n', pos);
    if (end == std::string_view::npos) end = data.size();
    Tokenizer tokens(data.substr(pos, end - pos));
    pos = end + 1;
    const std::string_view keyword = tokens.Next();
    if (line_number == 1) {
      if (keyword != "ply") Fail("not a PLY file (it does not start with a 'ply' line)");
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
      header.body_begin = std::min(pos, data.size());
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
// PLY body walk: checks that every value CGAL will read is there and readable.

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

// One ASCII value of `type`, as CGAL's operator>> will read it.
void CheckAsciiValue(const PlyElement& element, std::uint64_t item, const PlyProperty& property,
                     const PlyType& type, std::string_view token) {
  if (token.empty()) FailTruncated(element, item);
  bool finite = true;
  if (type.is_real) {
    double value = 0;
    float value32 = 0;
    const bool ok = type.size == 8 ? ParseReal(token, &value) : ParseReal(token, &value32);
    if (!ok) FailMalformed(element, item, property, Quoted(token) + " is not a number");
    finite = type.size == 8 ? std::isfinite(value) : std::isfinite(value32);
  } else {
    long long value = 0;
    if (!ParseInteger(token, &value)) {
      FailMalformed(element, item, property, Quoted(token) + " is not an integer");
    }
    if (value < type.min || value > type.max) {
      FailMalformed(element, item, property, Quoted(token) + " is out of range for " + type.name);
    }
  }
  if (finite) return;
  if (element.IsVertex() && property.count_type == nullptr) {
    for (int axis = 0; axis < 3; ++axis) {
      if (property.name == AxisName(axis)) Fail(NonFiniteCoordinate(item, axis, std::string(token)));
    }
  }
  FailMalformed(element, item, property, Quoted(token) + " is not finite (unreadable in ASCII PLY)");
}

void CheckAsciiPlyBody(const PlyHeader& header, std::string_view data, bool* trailing_data) {
  Tokenizer tokens(data, header.body_begin);
  for (const PlyElement& element : header.elements) {
    for (std::uint64_t item = 0; item < element.count; ++item) {
      for (const PlyProperty& property : element.properties) {
        if (property.count_type == nullptr) {
          CheckAsciiValue(element, item, property, *property.type, tokens.Next());
          continue;
        }
        const std::string_view length_token = tokens.Next();
        CheckAsciiValue(element, item, property, *property.count_type, length_token);
        long long length = 0;
        ParseInteger(length_token, &length);
        for (long long entry = 0; entry < length; ++entry) {
          CheckAsciiValue(element, item, property, *property.type, tokens.Next());
        }
      }
    }
  }
  *trailing_data = !tokens.Next().empty();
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

void CheckBinaryPlyBody(const PlyHeader& header, std::string_view data, bool* trailing_data) {
  const bool big_endian = header.format == PlyFormat::kBinaryBigEndian;
  std::uint64_t pos = header.body_begin;
  for (const PlyElement& element : header.elements) {
    const bool fixed_size = std::none_of(element.properties.begin(), element.properties.end(),
                                         [](const PlyProperty& p) { return p.count_type != nullptr; });
    if (fixed_size) {  // skip the whole element at once
      std::uint64_t item_bytes = 0;
      for (const PlyProperty& property : element.properties) item_bytes += property.type->size;
      const std::uint64_t remaining = data.size() - pos;
      if (item_bytes > 0 && element.count > remaining / item_bytes) {
        FailTruncated(element, remaining / item_bytes);
      }
      pos += element.count * item_bytes;
      continue;
    }
    for (std::uint64_t item = 0; item < element.count; ++item) {
      for (const PlyProperty& property : element.properties) {
        std::uint64_t length = 1;
        if (property.count_type != nullptr) {
          if (data.size() - pos < static_cast<std::uint64_t>(property.count_type->size)) {
            FailTruncated(element, item);
          }
          const long long signed_length =
              ReadBinaryInteger(data.data() + pos, *property.count_type, big_endian);
          if (signed_length < 0) {
            FailMalformed(element, item, property, "negative list length " + std::to_string(signed_length));
          }
          pos += property.count_type->size;
          length = static_cast<std::uint64_t>(signed_length);
        }
        // The check that keeps CGAL from allocating what a corrupt length claims.
        if (length > (data.size() - pos) / property.type->size) FailTruncated(element, item);
        pos += length * property.type->size;
      }
    }
  }
  *trailing_data = pos < data.size();
}

// ---------------------------------------------------------------------------
// Format readers: bytes to a polygon soup, or an Error.

PolygonSoup ReadPlySoup(std::string& data, std::vector<std::string>* notes) {
  const PlyHeader header = ParsePlyHeader(data);
  CheckPlyCounts(header, data.size());
  CheckPlyHeaderForCgal(header);
  bool trailing_data = false;
  if (header.format == PlyFormat::kAscii) {
    CheckAsciiPlyBody(header, data, &trailing_data);
  } else {
    CheckBinaryPlyBody(header, data, &trailing_data);
  }
  if (trailing_data) notes->push_back("ignored data after the last PLY element");

  PolygonSoup soup;
  MemoryBuffer buffer(data);
  std::istream stream(&buffer);
  if (!CGAL::IO::read_PLY(stream, soup.points, soup.polygons, CGAL::parameters::verbose(false))) {
    // Our checks passed, so this is a number operator>> refused, e.g. "0x1p3".
    Fail("malformed PLY data (CGAL's reader stopped after " + std::to_string(soup.points.size()) +
         " vertices and " + std::to_string(soup.polygons.size()) + " faces)");
  }
  return soup;
}

void CheckObjVertex(Tokenizer* tokens, int vertex, int line_number) {
  const std::string where = " (line " + std::to_string(line_number) + ")";
  for (int axis = 0; axis < 3; ++axis) {
    const std::string_view token = tokens->Next();
    if (token.empty()) Fail("vertex " + std::to_string(vertex) + " has fewer than 3 coordinates" + where);
    double value = 0;
    if (!ParseReal(token, &value)) {
      Fail("vertex " + std::to_string(vertex) + " has a malformed coordinate " + Quoted(token) + where);
    }
    if (!std::isfinite(value)) Fail(NonFiniteCoordinate(vertex, axis, std::string(token)) + where);
  }
}

// "f v", "f v/vt", "f v//vn", "f v/vt/vn" with nonzero, possibly negative, v.
void CheckObjFace(Tokenizer* tokens, int line_number) {
  for (std::string_view token = tokens->Next(); !token.empty() && token[0] != '#'; token = tokens->Next()) {
    const std::size_t slash = std::min(token.find('/'), token.size());
    long long index = 0;
    const bool valid = ParseInteger(token.substr(0, slash), &index) && index != 0 &&
                       std::abs(index) <= std::numeric_limits<int>::max() &&
                       token.find_first_not_of("0123456789-/", slash) == std::string_view::npos;
    if (!valid) {
      Fail("line " + std::to_string(line_number) + ": invalid face vertex " + Quoted(token) +
           " (OBJ indices are nonzero integers, negative ones relative)");
    }
  }
}

// Checks 'v' and 'f' lines and rewrites what CGAL misreads (see the file comment).
void PrepareObjText(std::string* data, std::vector<std::string>* notes) {
  int vertices = 0;
  int polylines = 0;
  std::size_t pos = 0;
  for (int line_number = 1; pos < data->size(); ++line_number) {
    std::size_t end = data->find('\n', pos);
    if (end == std::string::npos) end = data->size();
    std::replace(data->begin() + pos, data->begin() + end, '\t', ' ');
    const std::string_view line(data->data() + pos, end - pos);
    Tokenizer tokens(line);
    const std::string_view keyword = tokens.Next();
    if (keyword == "v") {
      CheckObjVertex(&tokens, vertices++, line_number);
    } else if (keyword == "f") {
      CheckObjFace(&tokens, line_number);
    } else if (keyword == "l") {
      (*data)[pos + (keyword.data() - line.data())] = '#';
      ++polylines;
    }
    pos = end + 1;
  }
  if (polylines > 0) notes->push_back("ignored " + std::to_string(polylines) + " polyline ('l') statements");
}

// The statement on the line CGAL read last: the one holding byte `offset - 1`.
[[noreturn]] void FailObjStatement(const std::string& data, std::size_t offset) {
  const std::size_t last = std::min(std::max<std::size_t>(offset, 1), data.size()) - 1;
  const int line = 1 + static_cast<int>(std::count(data.begin(), data.begin() + last, '\n'));
  const std::size_t begin = last == 0 ? 0 : data.rfind('\n', last - 1) + 1;  // npos + 1 == 0
  const std::string_view statement = Tokenizer(std::string_view(data).substr(begin)).Next();
  Fail("line " + std::to_string(line) + ": unsupported OBJ statement " + Quoted(statement));
}

PolygonSoup ReadObjSoup(std::string& data, std::vector<std::string>* notes) {
  PrepareObjText(&data, notes);
  PolygonSoup soup;
  MemoryBuffer buffer(data);
  std::istream stream(&buffer);
  if (CGAL::IO::read_OBJ(stream, soup.points, soup.polygons, CGAL::parameters::verbose(false))) return soup;
  // CGAL stops at the first statement it does not know. Having read everything, it
  // fails on an empty soup or an index beyond the vertices: CheckSoup says which.
  if (buffer.offset() == data.size()) CheckSoup(soup);
  FailObjStatement(data, buffer.offset());
}

// ---------------------------------------------------------------------------
// Conversion between soups and shellspace meshes.

// Fan-triangulates polygons (v0, v1, v2), (v0, v2, v3), ...; the soup is checked.
MeshData ToMeshData(const PolygonSoup& soup) {
  MeshData mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(soup.points.size()), 3);
  for (std::size_t v = 0; v < soup.points.size(); ++v) {
    const Point& p = soup.points[v];
    mesh.vertices.row(static_cast<Eigen::Index>(v)) << p.x(), p.y(), p.z();
  }
  std::size_t num_triangles = 0;
  std::size_t num_polygons = 0;
  for (const Polygon& polygon : soup.polygons) {
    num_triangles += polygon.size() - 2;
    num_polygons += polygon.size() > 3 ? 1 : 0;
  }
  mesh.faces.resize(static_cast<Eigen::Index>(num_triangles), 3);
  Eigen::Index t = 0;
  for (const Polygon& polygon : soup.polygons) {
    for (std::size_t corner = 1; corner + 1 < polygon.size(); ++corner, ++t) {
      mesh.faces.row(t) << static_cast<int>(polygon[0]), static_cast<int>(polygon[corner]),
          static_cast<int>(polygon[corner + 1]);
    }
  }
  if (num_polygons > 0) {
    mesh.notes.push_back(
        "triangulated " + std::to_string(num_polygons) + " polygons with more than 3 vertices into " +
        std::to_string(num_triangles - (soup.polygons.size() - num_polygons)) + " triangles");
  }
  return mesh;
}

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

MeshData ReadMesh(const std::string& path) {
  try {
    const std::string extension = MeshExtension(path);
    if (extension != "obj" && extension != "ply") {
      Fail("unsupported mesh file extension '" + extension + "' (expected .obj or .ply)");
    }
    std::string data = ReadFileContents(path);
    std::vector<std::string> notes;
    PolygonSoup soup;
    try {
      soup = extension == "obj" ? ReadObjSoup(data, &notes) : ReadPlySoup(data, &notes);
    } catch (const Error&) {
      throw;
    } catch (const std::exception& e) {  // e.g. std::bad_alloc from CGAL
      Fail(std::string("reading failed (") + e.what() + ")");
    }
    CheckSoup(soup);
    MeshData mesh = ToMeshData(soup);
    CheckFinite(mesh.vertices);
    mesh.notes.insert(mesh.notes.begin(), notes.begin(), notes.end());
    return mesh;
  } catch (const Error& e) {
    throw internal::FileError(path, e.what());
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
