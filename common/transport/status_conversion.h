// The project's Status of a transport result, for the processes (learner, actors, tools) that turn DDS
// failures into exit codes: a malformed option or a missing profile is the user's (exit 2), the rest a
// runtime failure (exit 1).
#pragma once

#include <string>

#include "common/status.h"
#include "common/transport/transport_status.h"

namespace rqf::transport {

// Ok if `status` is; else `what: <the transport's message>` with kInvalidArgument, kNotFound or kInternal.
inline Status ToStatus(const TransportStatus& status, const std::string& what) {
  if (status.ok()) return Status::Ok();
  StatusCode code = StatusCode::kInternal;
  if (status.code() == TransportCode::kInvalidArgument) code = StatusCode::kInvalidArgument;
  if (status.code() == TransportCode::kNotFound) code = StatusCode::kNotFound;
  return Status(code, what + ": " + status.ToString());
}

}  // namespace rqf::transport
