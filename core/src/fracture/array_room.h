// Room for an array that is about to be overwritten whole (assign, copy): its capacity grows by half
// again at least. std::vector's assign and copy-assignment allocate exactly the size asked for, so an
// array that grows a little every fracture step was reallocated at every step, and each fresh block's
// pages were faulted in afresh (the topology pass's per-face arrays: 0.4–1.6 MB each).
#pragma once

#include <algorithm>
#include <cstddef>
#include <vector>

namespace cleave::fracture_detail {

// Makes v's capacity at least n (contents are dropped when it has to grow: the caller overwrites them).
template <class T, class A>
void roomFor(std::vector<T, A>& v, std::size_t n) {
  if (v.capacity() >= n) return;
  v.clear();
  v.reserve(std::max(n, v.capacity() + v.capacity() / 2));
}

// v = std::vector(n, value) in v's own storage where it fits.
template <class T, class A>
void assignGrowing(std::vector<T, A>& v, std::size_t n, const T& value) {
  roomFor(v, n);
  v.assign(n, value);
}

// to = from in to's own storage where it fits.
template <class T, class A>
void copyGrowing(std::vector<T, A>& to, const std::vector<T, A>& from) {
  roomFor(to, from.size());
  to.assign(from.begin(), from.end());
}

}  // namespace cleave::fracture_detail
