#pragma once

#include <string>
#include <string_view>
#include <utility>

namespace rqf::transport {

// What a transport call can report. The DDS return codes of Fast DDS are translated into these in
// one place (dds_core.cc); nothing outside common/transport sees a DDS return code.
enum class TransportCode {
  kOk,
  kTimeout,             // the deadline passed: nothing matched, no data arrived, history still full
  kInvalidArgument,     // the caller passed something malformed (bad options, bad QoS)
  kNotFound,            // a profile file or profile name does not exist
  kPreconditionNotMet,  // the entity is not in a state that allows the call
  kOutOfResources,      // a resource limit of the history was reached
  kUnsupported,         // the DDS implementation does not support the request
  kInternal,            // any other DDS failure
};

// The result of a transport call: a code and, unless ok, a message that says what was attempted.
// Errors a caller can cause (a bad profile, a full history) are returned, never thrown or logged
// as fatal; the caller decides.
class [[nodiscard]] TransportStatus {
 public:
  // An ok status.
  TransportStatus() = default;
  TransportStatus(TransportCode code, std::string message) : code_(code), message_(std::move(message)) {}

  static TransportStatus Ok() { return TransportStatus(); }
  static TransportStatus Timeout(std::string message) {
    return TransportStatus(TransportCode::kTimeout, std::move(message));
  }
  static TransportStatus InvalidArgument(std::string message) {
    return TransportStatus(TransportCode::kInvalidArgument, std::move(message));
  }
  static TransportStatus NotFound(std::string message) {
    return TransportStatus(TransportCode::kNotFound, std::move(message));
  }
  static TransportStatus Internal(std::string message) {
    return TransportStatus(TransportCode::kInternal, std::move(message));
  }

  bool ok() const { return code_ == TransportCode::kOk; }
  bool IsTimeout() const { return code_ == TransportCode::kTimeout; }
  TransportCode code() const { return code_; }
  const std::string& message() const { return message_; }

  // "OK" or e.g. "TIMEOUT: write to rqf/transitions: history still full after 100 ms".
  std::string ToString() const;

 private:
  TransportCode code_ = TransportCode::kOk;
  std::string message_;
};

// "OK", "TIMEOUT", "INVALID_ARGUMENT", ...
std::string_view TransportCodeName(TransportCode code);

}  // namespace rqf::transport
