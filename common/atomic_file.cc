#include "common/atomic_file.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>
#include <utility>
#include <vector>

namespace rqf {
namespace {

constexpr std::string_view kTempInfix = ".tmp-";
constexpr int kTempRandomChars = 6;  // mkstemp's XXXXXX

Status ErrnoError(std::string_view what, const std::filesystem::path& path, int error) {
  std::string message(what);
  message += " '";
  message += path.string();
  message += "': ";
  message += std::strerror(error);
  return IoError(std::move(message));
}

// Writes all of `data`, retrying on EINTR and short writes.
Status WriteAll(int fd, std::string_view data, const std::filesystem::path& path) {
  while (!data.empty()) {
    const ssize_t written = ::write(fd, data.data(), data.size());
    if (written < 0) {
      if (errno == EINTR) continue;
      return ErrnoError("write to", path, errno);
    }
    data.remove_prefix(static_cast<size_t>(written));
  }
  return Status::Ok();
}

// Makes a completed rename in `dir` durable.
Status SyncDirectory(const std::filesystem::path& dir) {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return ErrnoError("open folder", dir, errno);
  const int rc = ::fsync(fd);
  const int error = errno;
  ::close(fd);
  if (rc != 0) return ErrnoError("fsync folder", dir, error);
  return Status::Ok();
}

std::filesystem::path ParentOrDot(const std::filesystem::path& path) {
  std::filesystem::path parent = path.parent_path();
  return parent.empty() ? std::filesystem::path(".") : parent;
}

}  // namespace

StatusOr<AtomicFileWriter> AtomicFileWriter::Open(const std::filesystem::path& path) {
  if (path.filename().empty()) return InvalidArgumentError("not a file path: '" + path.string() + "'");
  std::string hidden_name(1, '.');
  hidden_name += path.filename().string();
  std::string pattern = (ParentOrDot(path) / hidden_name).string();
  pattern += kTempInfix;
  pattern.append(kTempRandomChars, 'X');
  std::vector<char> buffer(pattern.begin(), pattern.end());
  buffer.push_back('\0');
  const int fd = ::mkostemp(buffer.data(), O_CLOEXEC);
  if (fd < 0) return ErrnoError("create temporary file for", path, errno);
  // mkstemp creates 0600; the result is an ordinary data file that other users may read.
  if (::fchmod(fd, 0644) != 0) {
    const int error = errno;
    ::close(fd);
    ::unlink(buffer.data());
    return ErrnoError("chmod temporary file for", path, error);
  }
  return AtomicFileWriter(path, std::filesystem::path(buffer.data()), fd);
}

AtomicFileWriter::AtomicFileWriter(AtomicFileWriter&& other) noexcept
    : path_(std::move(other.path_)),
      temp_path_(std::move(other.temp_path_)),
      fd_(std::exchange(other.fd_, -1)) {}

AtomicFileWriter& AtomicFileWriter::operator=(AtomicFileWriter&& other) noexcept {
  if (this != &other) {
    Abandon();
    path_ = std::move(other.path_);
    temp_path_ = std::move(other.temp_path_);
    fd_ = std::exchange(other.fd_, -1);
  }
  return *this;
}

AtomicFileWriter::~AtomicFileWriter() { Abandon(); }

Status AtomicFileWriter::Append(std::string_view data) {
  if (fd_ < 0) return InternalError("append to a finished atomic writer of '" + path_.string() + "'");
  Status status = WriteAll(fd_, data, temp_path_);
  if (!status.ok()) Abandon();
  return status;
}

Status AtomicFileWriter::Commit() {
  if (fd_ < 0) return InternalError("commit of a finished atomic writer of '" + path_.string() + "'");
  if (::fsync(fd_) != 0) {
    const Status status = ErrnoError("fsync", temp_path_, errno);
    Abandon();
    return status;
  }
  const int fd = std::exchange(fd_, -1);
  if (::close(fd) != 0) {
    const Status status = ErrnoError("close", temp_path_, errno);
    ::unlink(temp_path_.c_str());
    return status;
  }
  if (::rename(temp_path_.c_str(), path_.c_str()) != 0) {
    const Status status = ErrnoError("rename temporary file onto", path_, errno);
    ::unlink(temp_path_.c_str());
    return status;
  }
  return SyncDirectory(ParentOrDot(path_));
}

void AtomicFileWriter::Abandon() {
  if (fd_ < 0) return;
  ::close(std::exchange(fd_, -1));
  ::unlink(temp_path_.c_str());
}

bool IsDiskFull(const Status& status) {
  if (status.code() != StatusCode::kIoError) return false;
  for (const int error : {ENOSPC, EDQUOT}) {
    if (status.message().find(std::strerror(error)) != std::string::npos) return true;
  }
  return false;
}

int64_t FreeBytes(const std::filesystem::path& path) {
  struct statvfs fs {};
  if (::statvfs(path.c_str(), &fs) != 0) return -1;
  return int64_t(fs.f_bavail) * int64_t(fs.f_frsize);
}

Status WriteFileAtomically(const std::filesystem::path& path, std::string_view contents) {
  RQF_ASSIGN_OR_RETURN(AtomicFileWriter writer, AtomicFileWriter::Open(path));
  RQF_RETURN_IF_ERROR(writer.Append(contents));
  return writer.Commit();
}

bool IsAtomicTempFileName(std::string_view file_name) {
  // ".<name>.tmp-XXXXXX" with a non-empty name.
  if (file_name.size() < 1 + 1 + kTempInfix.size() + kTempRandomChars || file_name.front() != '.')
    return false;
  const size_t infix_at = file_name.size() - kTempRandomChars - kTempInfix.size();
  return file_name.substr(infix_at, kTempInfix.size()) == kTempInfix;
}

StatusOr<int> RemoveAbandonedTempFiles(const std::filesystem::path& dir) {
  std::error_code error;
  std::filesystem::directory_iterator it(dir, error);
  if (error) return IoError("list folder '" + dir.string() + "': " + error.message());
  int removed = 0;
  for (const auto& entry : it) {
    if (!entry.is_regular_file(error) || !IsAtomicTempFileName(entry.path().filename().string())) continue;
    if (!std::filesystem::remove(entry.path(), error) || error) {
      return IoError("remove '" + entry.path().string() + "': " + error.message());
    }
    ++removed;
  }
  return removed;
}

}  // namespace rqf
