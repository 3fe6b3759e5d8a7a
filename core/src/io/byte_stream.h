// ByteWriter / ByteReader: bounds-checked binary serialisation of POD values and arrays (snapshots).
#pragma once

#include <cstdint>
#include <cstring>
#include <span>
#include <string>
#include <type_traits>
#include <vector>

namespace cleave {

class ByteWriter {
 public:
  template <class T>
  void put(const T& v) {
    static_assert(std::is_trivially_copyable_v<T>);
    const auto* b = reinterpret_cast<const std::uint8_t*>(&v);
    bytes.insert(bytes.end(), b, b + sizeof(T));
  }
  // T: trivially copyable, or a fixed-size Eigen type (plain coefficients, safe to copy as bytes).
  template <class T>
  void putArray(const std::vector<T>& a) {
    put<std::uint64_t>(a.size());
    if (a.empty()) return;  // data() may be null
    const auto* b = reinterpret_cast<const std::uint8_t*>(a.data());
    bytes.insert(bytes.end(), b, b + a.size() * sizeof(T));
  }
  std::vector<std::uint8_t> bytes;
};

// Every read checks the remaining length first; a failed read sets `error` and returns false.
class ByteReader {
 public:
  explicit ByteReader(std::span<const std::uint8_t> data) : data_(data) {}
  template <class T>
  bool get(T& v, const char* what) {
    if (!error.empty()) return false;
    if (data_.size() - pos_ < sizeof(T)) return fail(what, "truncated");
    std::memcpy(&v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return true;
  }
  // Rejects counts that do not fit in the remaining bytes before allocating.
  template <class T>
  bool getArray(std::vector<T>& a, const char* what, std::uint64_t expectedCount = UINT64_MAX) {
    std::uint64_t n = 0;
    if (!get(n, what)) return false;
    if (expectedCount != UINT64_MAX && n != expectedCount) return fail(what, "has the wrong length");
    if (n > (data_.size() - pos_) / sizeof(T)) return fail(what, "length exceeds the data");
    a.resize(n);
    if (n > 0) std::memcpy(static_cast<void*>(a.data()), data_.data() + pos_, n * sizeof(T));  // data() may be null
    pos_ += n * sizeof(T);
    return true;
  }
  bool atEnd() const { return pos_ == data_.size(); }
  bool fail(const char* what, const char* problem) {
    if (error.empty()) error = std::string(what) + " " + problem;
    return false;
  }
  std::string error;

 private:
  std::span<const std::uint8_t> data_;
  size_t pos_ = 0;
};

// FNV-1a over raw bytes: a stable hash for determinism checks.
inline std::uint64_t fnv1a(const void* data, size_t n, std::uint64_t h = 1469598103934665603ull) {
  const auto* b = static_cast<const std::uint8_t*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
  return h;
}
template <class T>
std::uint64_t fnv1aArray(const std::vector<T>& a, std::uint64_t h) {
  return fnv1a(a.data(), a.size() * sizeof(T), h);
}

}  // namespace cleave
