// Result<T>: a value or a readable error message; returned by every loader, cook function, validator
// and setter that can refuse its input. Result<void>: success or a message.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>

namespace cleave {

struct Error {
  std::string message;  // names the source (file, line, element) and the problem
};

template <class T>
class Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT(google-explicit-constructor)
  Result(Error error) : error_(std::move(error.message)) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return value_.has_value(); }
  explicit operator bool() const { return ok(); }
  const std::string& error() const { return error_; }

  T& value() & {
    check();
    return *value_;
  }
  const T& value() const& {
    check();
    return *value_;
  }
  T&& value() && {
    check();
    return std::move(*value_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  void check() const {
    if (!value_) throw std::runtime_error("cleave::Result has no value: " + error_);
  }
  std::optional<T> value_;
  std::string error_;
};

// Success (default-constructed) or an error message.
template <>
class Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error.message)), failed_(true) {}  // NOLINT(google-explicit-constructor)

  bool ok() const { return !failed_; }
  explicit operator bool() const { return ok(); }
  const std::string& error() const { return error_; }
  // Throws when this is an error (for callers that treat an error as a bug).
  void value() const {
    if (failed_) throw std::runtime_error("cleave::Result failed: " + error_);
  }

 private:
  std::string error_;
  bool failed_ = false;
};

}  // namespace cleave
