// The folder of the running executable, for finding what is installed beside it (an installed rqf-launch
// starts the rqf-learner and rqf-actor of its own bin/, an installed actor reads share/rqf/assets).
#pragma once

#include <filesystem>
#include <string>
#include <system_error>

namespace rqf {

// The folder of /proc/self/exe's target; empty where it cannot be read.
inline std::filesystem::path ExecutableDirectory() {
  std::error_code error;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", error);
  return error ? std::filesystem::path() : exe.parent_path();
}

// `name` beside the running executable if a file of that name is there, else `fallback`.
inline std::string BesideExecutableOr(const std::string& name, const std::string& fallback) {
  const std::filesystem::path dir = ExecutableDirectory();
  std::error_code error;
  if (!dir.empty() && std::filesystem::is_regular_file(dir / name, error)) return (dir / name).string();
  return fallback;
}

}  // namespace rqf
