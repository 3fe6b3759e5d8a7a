// PageArray<T>: an array of plain values T whose growth does not move its contents into fresh pages.
//
// A std::vector grows by allocating a new block and copying into it. For a block of megabytes every page
// of the copy is a first-touch page fault (their cost: docs/performance.md), and the topology pass's
// per-face arrays all outgrow their blocks in the same call. Here a large block is
// its own anonymous mapping, grown by mremap: the kernel moves the page table, so what the array holds is
// neither copied nor faulted again, and the spare capacity is address space that takes memory only when
// first written. Small blocks (and every block off Linux) use realloc. Contents past size() are not kept
// by a shrink; growth by resize/assign writes the new elements (vector semantics).
#pragma once

#include <algorithm>
#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <new>
#include <type_traits>
#include <utility>
#include <vector>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace cleave {

namespace page_array_detail {
inline std::atomic<std::size_t> mappedBytes{0};
}

// Bytes held in PageArray mappings, process-wide: malloc's statistics do not see them (soak, tests).
inline std::size_t pageArrayMappedBytes() { return page_array_detail::mappedBytes.load(std::memory_order_relaxed); }

template <class T>
class PageArray {
  // Moved by memcpy and mremap: trivially copy-constructible (std::pair of scalars too) and destructible.
  static_assert(std::is_trivially_copy_constructible_v<T> && std::is_trivially_destructible_v<T>);

 public:
  using value_type = T;
  using iterator = T*;
  using const_iterator = const T*;

  PageArray() = default;
  PageArray(const PageArray& o) { *this = o; }
  PageArray(PageArray&& o) noexcept { swap(o); }
  PageArray& operator=(const PageArray& o) {
    if (this != &o) assign(o.begin(), o.end());
    return *this;
  }
  PageArray& operator=(PageArray&& o) noexcept {
    PageArray(std::move(o)).swap(*this);
    return *this;
  }
  ~PageArray() { release(); }

  size_t size() const { return size_; }
  size_t capacity() const { return capacity_; }
  bool empty() const { return size_ == 0; }
  T* data() { return data_; }
  const T* data() const { return data_; }
  T* begin() { return data_; }
  T* end() { return data_ + size_; }
  const T* begin() const { return data_; }
  const T* end() const { return data_ + size_; }
  T& operator[](size_t i) { return data_[i]; }
  const T& operator[](size_t i) const { return data_[i]; }
  T& back() { return data_[size_ - 1]; }
  const T& back() const { return data_[size_ - 1]; }

  void clear() { size_ = 0; }
  void reserve(size_t n) {
    if (n > capacity_) grow(n);
  }
  void resize(size_t n) { resize(n, T{}); }
  void resize(size_t n, const T& value) {
    if (n > size_) {
      const T v = value;  // value may lie in this array
      reserveFor(n);
      std::fill(data_ + size_, data_ + n, v);
    }
    size_ = n;
  }
  void assign(size_t n, const T& value) {
    const T v = value;
    reserveFor(n);
    std::fill(data_, data_ + n, v);
    size_ = n;
  }
  template <class It>
    requires(!std::is_integral_v<It>)
  void assign(It first, It last) {
    const size_t n = static_cast<size_t>(std::distance(first, last));
    reserveFor(n);
    std::copy(first, last, data_);
    size_ = n;
  }
  template <class It>  // [first, last) must not lie in this array
  void append(It first, It last) {
    const size_t n = static_cast<size_t>(std::distance(first, last));
    reserveFor(size_ + n);
    std::copy(first, last, data_ + size_);
    size_ += n;
  }
  void push_back(const T& value) {
    if (size_ == capacity_) {
      const T copy = value;  // value may lie in this array
      reserveFor(size_ + 1);
      data_[size_++] = copy;
      return;
    }
    data_[size_++] = value;
  }
  template <class... Args>
  void emplace_back(Args&&... args) {
    push_back(T{std::forward<Args>(args)...});
  }
  friend bool operator==(const PageArray& a, const PageArray& b) { return std::equal(a.begin(), a.end(), b.begin(), b.end()); }
  void swap(PageArray& o) noexcept {
    std::swap(data_, o.data_);
    std::swap(size_, o.size_);
    std::swap(capacity_, o.capacity_);
    std::swap(mapped_, o.mapped_);
  }

 private:
  // Blocks from this size on are mappings of their own (what realloc would copy is larger than a few pages).
  static constexpr size_t kMappedBytes = size_t{64} << 10;
  static constexpr size_t kPageBytes = 4096;

  void reserveFor(size_t n) {
    if (n > capacity_) grow(std::max(n, 2 * capacity_));  // geometric: spare room is only address space
  }
  void grow(size_t n) {
    size_t bytes = n * sizeof(T);
#if defined(__linux__)
    if (bytes >= kMappedBytes) {
      bytes = (bytes + kPageBytes - 1) / kPageBytes * kPageBytes;
      void* p;
      if (mapped_) {
        p = mremap(static_cast<void*>(data_), mappedLength(), bytes, MREMAP_MAYMOVE);
      } else {
        p = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
        if (p != MAP_FAILED && size_ > 0) std::memcpy(p, static_cast<const void*>(data_), size_ * sizeof(T));
        if (p != MAP_FAILED) std::free(static_cast<void*>(data_));
      }
      if (p == MAP_FAILED) throw std::bad_alloc();
      page_array_detail::mappedBytes.fetch_add(bytes - (mapped_ ? mappedLength() : 0), std::memory_order_relaxed);
      data_ = static_cast<T*>(p);
      capacity_ = bytes / sizeof(T);
      mapped_ = true;
      return;
    }
#endif
    void* p = std::realloc(static_cast<void*>(data_), bytes);
    if (!p) throw std::bad_alloc();
    data_ = static_cast<T*>(p);
    capacity_ = n;
  }
  // The mapping's length: capacity_ elements rounded up to whole pages (what mmap gave).
  size_t mappedLength() const { return (capacity_ * sizeof(T) + kPageBytes - 1) / kPageBytes * kPageBytes; }
  void release() {
#if defined(__linux__)
    if (mapped_) {
      munmap(static_cast<void*>(data_), mappedLength());
      page_array_detail::mappedBytes.fetch_sub(mappedLength(), std::memory_order_relaxed);
      return;
    }
#endif
    std::free(static_cast<void*>(data_));
  }

  T* data_ = nullptr;
  size_t size_ = 0, capacity_ = 0;
  bool mapped_ = false;  // data_ is a mapping of capacity_ elements (a whole number of pages)
};

// For a std::vector (an array of the public API) about to be overwritten whole with n elements: when n
// exceeds its capacity, an empty block of twice that, so that its growth takes a fresh block (every page
// of it first-touched) at each doubling, not at every call as an exact-size copy-assignment does.
template <class T>
void reserveToOverwrite(std::vector<T>& v, size_t n) {
  if (v.capacity() >= n) return;
  v.clear();
  v.reserve(2 * n);
}

}  // namespace cleave
