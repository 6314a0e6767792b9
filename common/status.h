// Status and StatusOr<T>: errors a caller can cause (bad config, missing file, corrupt input) returned as
// values with a message, instead of exceptions or exits deep inside a library. A process's main() turns
// the final Status into an exit code with ExitCodeFor(): 2 for usage errors (bad config or command line),
// 1 for everything else.
#pragma once

#include <cstdlib>
#include <string>
#include <string_view>
#include <utility>
#include <variant>

namespace rqf {

enum class StatusCode {
  kOk = 0,
  kInvalidArgument,     // bad config, override or command-line value (exit 2)
  kNotFound,            // a file or resource named by the user does not exist (exit 2)
  kFailedPrecondition,  // the system is not in a state to do it, e.g. resuming a run with another config
  kIoError,             // reading or writing a file or device failed
  kDataLoss,            // stored data is truncated or corrupt
  kInternal,            // a bug or an unexpected failure of a library
};

// The code's name, e.g. "InvalidArgument".
inline std::string_view StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "OK";
    case StatusCode::kInvalidArgument:
      return "InvalidArgument";
    case StatusCode::kNotFound:
      return "NotFound";
    case StatusCode::kFailedPrecondition:
      return "FailedPrecondition";
    case StatusCode::kIoError:
      return "IoError";
    case StatusCode::kDataLoss:
      return "DataLoss";
    case StatusCode::kInternal:
      return "Internal";
  }
  return "Unknown";
}

class [[nodiscard]] Status {
 public:
  // OK.
  Status() = default;
  Status(StatusCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static Status Ok() { return Status(); }

  bool ok() const { return code_ == StatusCode::kOk; }
  StatusCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // "OK" or "<CodeName>: <message>".
  std::string ToString() const {
    if (ok()) return "OK";
    std::string text(StatusCodeName(code_));
    text += ": ";
    text += message_;
    return text;
  }

  // A copy with `context` and ": " in front of the message, e.g. Annotate("loading configs/x.textproto");
  // OK stays OK.
  Status Annotate(std::string_view context) const {
    if (ok()) return *this;
    std::string text(context);
    text += ": ";
    text += message_;
    return Status(code_, std::move(text));
  }

  friend bool operator==(const Status&, const Status&) = default;

 private:
  StatusCode code_ = StatusCode::kOk;
  std::string message_;
};

inline Status InvalidArgumentError(std::string message) {
  return Status(StatusCode::kInvalidArgument, std::move(message));
}
inline Status NotFoundError(std::string message) { return Status(StatusCode::kNotFound, std::move(message)); }
inline Status FailedPreconditionError(std::string message) {
  return Status(StatusCode::kFailedPrecondition, std::move(message));
}
inline Status IoError(std::string message) { return Status(StatusCode::kIoError, std::move(message)); }
inline Status DataLossError(std::string message) { return Status(StatusCode::kDataLoss, std::move(message)); }
inline Status InternalError(std::string message) { return Status(StatusCode::kInternal, std::move(message)); }

// Process exit code for a final status: 0 OK, 2 usage errors (kInvalidArgument, kNotFound), 1 otherwise.
inline int ExitCodeFor(const Status& status) {
  switch (status.code()) {
    case StatusCode::kOk:
      return 0;
    case StatusCode::kInvalidArgument:
    case StatusCode::kNotFound:
      return 2;
    default:
      return 1;
  }
}

// Either a value or a non-OK Status. Accessing value() of an error aborts (a programmer error).
template <typename T>
class [[nodiscard]] StatusOr {
 public:
  // REQUIRES: !status.ok() (an OK status carries no value; that aborts).
  StatusOr(Status status) : state_(std::move(status)) {  // NOLINT: implicit by design
    if (std::get<Status>(state_).ok()) std::abort();
  }
  StatusOr(T value) : state_(std::move(value)) {}  // NOLINT: implicit by design

  bool ok() const { return std::holds_alternative<T>(state_); }
  // OK when a value is held.
  const Status& status() const {
    static const Status kOk;
    return ok() ? kOk : std::get<Status>(state_);
  }

  const T& value() const& { return CheckedValue(); }
  T& value() & { return const_cast<T&>(CheckedValue()); }
  T&& value() && { return std::move(const_cast<T&>(CheckedValue())); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  const T& CheckedValue() const {
    if (!ok()) std::abort();
    return std::get<T>(state_);
  }
  std::variant<Status, T> state_;
};

}  // namespace rqf

// Returns from the enclosing function if `expr` (a Status) is not OK.
#define RQF_RETURN_IF_ERROR(expr)              \
  do {                                         \
    ::rqf::Status rqf_status_ = (expr);        \
    if (!rqf_status_.ok()) return rqf_status_; \
  } while (false)

#define RQF_STATUS_CONCAT_INNER_(a, b) a##b
#define RQF_STATUS_CONCAT_(a, b) RQF_STATUS_CONCAT_INNER_(a, b)

// `RQF_ASSIGN_OR_RETURN(auto x, FunctionReturningStatusOr());` declares/assigns `x` from the value, or
// returns the error from the enclosing function.
#define RQF_ASSIGN_OR_RETURN(lhs, expr) \
  RQF_ASSIGN_OR_RETURN_IMPL_(RQF_STATUS_CONCAT_(rqf_statusor_, __LINE__), lhs, expr)
#define RQF_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
  auto tmp = (expr);                               \
  if (!tmp.ok()) return tmp.status();              \
  lhs = std::move(tmp).value()
