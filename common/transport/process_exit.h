// The end of every rqf process's main(): the error (if any) logged, Fast DDS's log thread stopped before spdlog
// shuts down (it would log into a destroyed logger), and the exit code of the status (0, 2 usage/config, 1).
#pragma once

#include <string_view>

#include <spdlog/spdlog.h>

#include "common/status.h"
#include "common/transport/participant.h"

namespace rqf::transport {

inline int FinishProcess(std::string_view process, const Status& status) {
  if (!status.ok()) spdlog::error("{}: {}", process, status.ToString());
  StopDdsLogging();
  spdlog::shutdown();
  return status.ok() ? 0 : ExitCodeFor(status);
}

}  // namespace rqf::transport
