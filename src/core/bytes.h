// Internal: a binary encoding of results (numbers, strings, arrays in the machine's
// byte order, so a value read back has the bits it was written with) and a hash of
// bytes. They carry an item's result between processes and into a run's journal
// (shellspace/item_source.h); neither is meant to be read on another architecture.
#ifndef SHELLSPACE_SRC_CORE_BYTES_H_
#define SHELLSPACE_SRC_CORE_BYTES_H_

#include <cstdint>
#include <cstring>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "shellspace/types.h"

namespace shellspace {
namespace internal {

// FNV-1a, 64 bits, of `size` bytes, continuing from `hash` (a checksum and a
// fingerprint, not a cryptographic hash). Cost: one multiplication per byte.
inline uint64_t Fnv1a(const void* data, size_t size, uint64_t hash = 14695981039346656037ull) {
  const unsigned char* bytes = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) hash = (hash ^ bytes[i]) * 1099511628211ull;
  return hash;
}
inline uint64_t Fnv1a(const std::string& bytes, uint64_t hash = 14695981039346656037ull) {
  return Fnv1a(bytes.data(), bytes.size(), hash);
}

// Appends values to a byte string.
class ByteWriter {
 public:
  template <typename T>
  ByteWriter& Put(const T& value) {
    static_assert(std::is_trivially_copyable<T>::value, "Put: plain values only");
    bytes_.append(reinterpret_cast<const char*>(&value), sizeof(T));
    return *this;
  }
  ByteWriter& Put(bool value) { return Put<uint8_t>(value ? 1 : 0); }
  ByteWriter& PutString(const std::string& text) {
    Put<uint64_t>(text.size());
    bytes_ += text;
    return *this;
  }
  // Rows, columns, then the coefficients in storage order.
  template <typename Derived>
  ByteWriter& PutMatrix(const Eigen::PlainObjectBase<Derived>& matrix) {
    Put<int64_t>(matrix.rows());
    Put<int64_t>(matrix.cols());
    bytes_.append(reinterpret_cast<const char*>(matrix.data()), sizeof(typename Derived::Scalar) * matrix.size());
    return *this;
  }
  ByteWriter& PutMask(const std::vector<bool>& mask) {
    Put<uint64_t>(mask.size());
    for (bool b : mask) Put(b);
    return *this;
  }
  const std::string& bytes() const { return bytes_; }
  std::string Take() { return std::move(bytes_); }

 private:
  std::string bytes_;
};

// Reads what a ByteWriter wrote, in the same order; reading past the end, or a size
// that does not fit, throws Error("WHAT: truncated record").
class ByteReader {
 public:
  ByteReader(const std::string& bytes, std::string what) : bytes_(bytes), what_(std::move(what)) {}
  template <typename T>
  T Get() {
    static_assert(std::is_trivially_copyable<T>::value, "Get: plain values only");
    T value;
    std::memcpy(&value, Take(sizeof(T)), sizeof(T));
    return value;
  }
  bool GetBool() { return Get<uint8_t>() != 0; }
  std::string GetString() {
    const uint64_t size = Get<uint64_t>();
    return std::string(Take(size), size);
  }
  template <typename Matrix>
  Matrix GetMatrix() {
    const int64_t rows = Get<int64_t>(), cols = Get<int64_t>();
    if (rows < 0 || cols < 0 || (Matrix::ColsAtCompileTime > 0 && cols != Matrix::ColsAtCompileTime))
      throw Error(what_ + ": bad matrix size in record");
    Matrix matrix(rows, cols);
    const size_t size = sizeof(typename Matrix::Scalar) * static_cast<size_t>(rows * cols);
    std::memcpy(matrix.data(), Take(size), size);
    return matrix;
  }
  bool at_end() const { return offset_ == bytes_.size(); }

 private:
  const char* Take(uint64_t size) {
    if (size > bytes_.size() - offset_) throw Error(what_ + ": truncated record");
    const char* at = bytes_.data() + offset_;
    offset_ += size;
    return at;
  }
  const std::string& bytes_;
  std::string what_;
  size_t offset_ = 0;
};

}  // namespace internal
}  // namespace shellspace

#endif  // SHELLSPACE_SRC_CORE_BYTES_H_
