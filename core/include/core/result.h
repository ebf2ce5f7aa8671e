// core/result.h — a value or an Error that says what failed (device and runtime failures are
// values).
#pragma once

#include <cassert>
#include <string>
#include <utility>
#include <variant>

namespace periscope::core {

struct Error {
  std::string message;  // a sentence naming what was wrong: the file, key, device or field
};

// Result<T>: what a factory or parser returns instead of throwing or two-phase init.
template <class T>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::move(value)) {}      // NOLINT: implicit by design
  Result(Error error) : v_(std::move(error)) {}  // NOLINT

  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }

  T& value() & {
    assert(ok() && "Result::value() called on an error; check ok() first");
    return std::get<0>(v_);
  }
  const T& value() const& {
    assert(ok() && "Result::value() called on an error; check ok() first");
    return std::get<0>(v_);
  }
  T&& value() && {
    assert(ok() && "Result::value() called on an error; check ok() first");
    return std::get<0>(std::move(v_));
  }
  const Error& error() const {
    assert(!ok() && "Result::error() called on a value");
    return std::get<1>(v_);
  }
  T* operator->() { return &value(); }
  const T* operator->() const { return &value(); }
  T& operator*() & { return value(); }
  const T& operator*() const& { return value(); }

 private:
  std::variant<T, Error> v_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error error) : error_(std::move(error)), ok_(false) {}  // NOLINT
  bool ok() const { return ok_; }
  explicit operator bool() const { return ok_; }
  const Error& error() const {
    assert(!ok_ && "Result::error() called on a success");
    return error_;
  }

 private:
  Error error_;
  bool ok_ = true;
};

using Status = Result<void>;

}  // namespace periscope::core
