#include "learner/run_identity.h"

#include <cctype>
#include <chrono>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <random>
#include <sstream>

#include "common/atomic_file.h"

namespace rqf {

std::string NewRunId(std::string_view run_name) {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm utc{};
  gmtime_r(&now, &utc);
  char stamp[32];
  std::strftime(stamp, sizeof(stamp), "%Y%m%dT%H%M%S", &utc);
  std::random_device device;
  char suffix[16];
  std::snprintf(suffix, sizeof(suffix), "%08x", unsigned(device()));
  std::string id(run_name);
  id += '-';
  id += stamp;
  id += '-';
  id += suffix;
  return id;
}

StatusOr<std::string> ReadRunId(const std::filesystem::path& run_dir) {
  const std::filesystem::path path = run_dir / kRunIdFileName;
  std::error_code error;
  if (!std::filesystem::exists(path, error)) {
    return NotFoundError("no run id in " + run_dir.string() + " (" + path.string() + " does not exist)");
  }
  std::ifstream in(path);
  if (!in) return IoError("cannot read " + path.string());
  std::string id;
  std::getline(in, id);
  while (!id.empty() && std::isspace(static_cast<unsigned char>(id.back()))) id.pop_back();
  if (id.empty()) return DataLossError(path.string() + " is empty");
  for (char c : id) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') {
      return DataLossError(path.string() + " holds a malformed run id '" + id + "'");
    }
  }
  return id;
}

Status WriteRunId(const std::filesystem::path& run_dir, std::string_view run_id) {
  std::string text(run_id);
  text += '\n';
  return WriteFileAtomically(run_dir / kRunIdFileName, text);
}

StatusOr<std::filesystem::path> NewRunDirectory(const std::filesystem::path& default_dir,
                                                const std::filesystem::path& asked) {
  std::error_code ec;
  if (!asked.empty()) {
    if (std::filesystem::exists(asked, ec) && !std::filesystem::is_directory(asked, ec)) {
      return InvalidArgumentError("--run-dir " + asked.string() + " is a file, not a directory");
    }
    StatusOr<std::string> stored = ReadRunId(asked);
    if (stored.ok()) {
      return InvalidArgumentError("run directory " + asked.string() + " already holds run '" + *stored +
                                  "': pass --resume to continue it, or another --run-dir");
    }
    if (stored.status().code() != StatusCode::kNotFound) return stored.status();
    return asked;
  }
  std::filesystem::path dir = default_dir;
  for (int n = 2; std::filesystem::exists(dir / kRunIdFileName, ec) ||
                  (std::filesystem::exists(dir, ec) && !std::filesystem::is_directory(dir, ec));
       ++n) {
    dir = default_dir.string() + "-" + std::to_string(n);
  }
  return dir;
}

Status CheckHoldsARun(const std::filesystem::path& run_dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(run_dir, ec)) {
    return InvalidArgumentError("--resume: " + run_dir.string() + " is not a run directory (no such folder)");
  }
  StatusOr<std::string> stored = ReadRunId(run_dir);
  if (stored.status().code() == StatusCode::kNotFound) {
    return InvalidArgumentError("--resume: " + run_dir.string() + " holds no run (no " + std::string(kRunIdFileName) +
                                " file): start a new run with --config instead");
  }
  return stored.status();
}

}  // namespace rqf
