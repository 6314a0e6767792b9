#include "actor/mujoco_handlers.h"

#include <mujoco/mujoco.h>
#include <spdlog/spdlog.h>

#include <mutex>

namespace rqf {
namespace {

void OnMujocoError(const char* message) {
  spdlog::error("MuJoCo error: {}", message);
  // MuJoCo's own handler would exit; throwing returns control to the caller of the MuJoCo function.
  throw MujocoError(std::string("MuJoCo error: ") + message);
}

void OnMujocoWarning(const char* message) { spdlog::warn("MuJoCo warning: {}", message); }

}  // namespace

void InstallMujocoHandlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = &OnMujocoError;
    mju_user_warning = &OnMujocoWarning;
  });
}

}  // namespace rqf
