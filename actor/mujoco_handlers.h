// MuJoCo's process-wide error and warning hooks, routed to spdlog.
//
// MuJoCo's defaults are unusable in a service: an error prints, waits for Enter and exits; a warning is
// appended to MUJOCO_LOG.TXT in the working directory. The project's handlers log through spdlog instead,
// and an error becomes a C++ exception (MujocoError) that unwinds out of the MuJoCo call that raised it.
#pragma once

#include <stdexcept>
#include <string>

namespace rqf {

// Thrown by the installed error handler. After it, the mjData involved is in an undefined state: reset it.
class MujocoError : public std::runtime_error {
 public:
  explicit MujocoError(const std::string& message) : std::runtime_error(message) {}
};

// Installs the handlers (mju_user_error, mju_user_warning). Idempotent and thread-safe; AntModel::Load calls
// it.
void InstallMujocoHandlers();

}  // namespace rqf
