#include "common/transport/transport_status.h"

namespace rqf::transport {

std::string_view TransportCodeName(TransportCode code) {
  switch (code) {
    case TransportCode::kOk:
      return "OK";
    case TransportCode::kTimeout:
      return "TIMEOUT";
    case TransportCode::kInvalidArgument:
      return "INVALID_ARGUMENT";
    case TransportCode::kNotFound:
      return "NOT_FOUND";
    case TransportCode::kPreconditionNotMet:
      return "PRECONDITION_NOT_MET";
    case TransportCode::kOutOfResources:
      return "OUT_OF_RESOURCES";
    case TransportCode::kUnsupported:
      return "UNSUPPORTED";
    case TransportCode::kInternal:
      return "INTERNAL";
  }
  return "UNKNOWN";
}

std::string TransportStatus::ToString() const {
  if (ok()) return "OK";
  std::string text(TransportCodeName(code_));
  text += ": ";
  text += message_;
  return text;
}

}  // namespace rqf::transport
