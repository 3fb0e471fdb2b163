// i2a::Status and i2a::Result<T>: error values for every fallible call.
//
// Nothing in i2a-rt throws across a public API. A failure is a Status whose
// message names the offending thing (file, tensor, field, value) and what was
// expected, e.g. "tensor 'prediction_head.traj_encoder.weight': expected
// shape (120, 9), got (60, 9)". Messages are built only on the error path, so
// the hot path never allocates for a successful call.
#pragma once

#include <optional>
#include <string>
#include <utility>

namespace i2a {

class [[nodiscard]] Status {
 public:
  Status() = default;  // ok
  static Status ok() { return Status(); }
  static Status error(std::string message) { return Status(std::move(message), true); }

  bool is_ok() const { return !failed_; }
  const std::string& message() const { return message_; }

  // Prefixes context onto an error ("file 'x.i2a': " + message); no-op when ok.
  Status with_context(const std::string& context) const {
    return failed_ ? Status(context + message_, true) : Status();
  }

 private:
  Status(std::string message, bool failed) : message_(std::move(message)), failed_(failed) {}
  std::string message_;
  bool failed_ = false;
};

template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}  // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {}  // NOLINT: must be an error

  bool is_ok() const { return value_.has_value(); }
  const Status& status() const { return status_; }
  T& value() & { return *value_; }
  const T& value() const& { return *value_; }
  T&& value() && { return std::move(*value_); }
  T* operator->() { return &*value_; }
  const T* operator->() const { return &*value_; }

 private:
  std::optional<T> value_;
  Status status_;
};

}  // namespace i2a

#define I2A_RETURN_IF_ERROR(expr)              \
  do {                                         \
    ::i2a::Status i2a_status_ = (expr);        \
    if (!i2a_status_.is_ok()) return i2a_status_; \
  } while (0)
