// A cache or scratch member that a copy of its owner does not take: the copy starts from T{} (a cache
// not valid, scratch empty) and rebuilds it on first use, so copies and snapshots of a body stay small.
// Moves keep the contents.
#pragma once

#include <utility>

namespace cleave {

template <class T>
struct DroppedOnCopy : T {
  DroppedOnCopy() = default;
  DroppedOnCopy(const DroppedOnCopy&) : T() {}
  DroppedOnCopy(DroppedOnCopy&&) noexcept = default;
  DroppedOnCopy& operator=(const DroppedOnCopy& o) {
    if (this != &o) T::operator=(T());
    return *this;
  }
  DroppedOnCopy& operator=(DroppedOnCopy&&) noexcept = default;
  DroppedOnCopy& operator=(T&& value) {
    T::operator=(std::move(value));
    return *this;
  }
  ~DroppedOnCopy() = default;
};

}  // namespace cleave
