#include "tools/record/recording_writer.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <system_error>
#include <utility>

#include "tools/record/recording_format.h"

namespace rqf {
namespace {

std::string ErrnoText(int error) { return std::strerror(error); }

}  // namespace

std::string RecordingWriterOptions::Validate() const {
  if (flush_bytes == 0) return "flush_bytes must be positive";
  if (flush_bytes > recording_format::kMaxPayloadBytes)
    return "flush_bytes must be at most " + std::to_string(recording_format::kMaxPayloadBytes);
  if (flush_interval.count() < 0) return "flush_interval must not be negative";
  return "";
}

StatusOr<std::unique_ptr<RecordingWriter>> RecordingWriter::Open(const std::filesystem::path& path,
                                                                 recording::RecordingHeader header,
                                                                 const RecordingWriterOptions& options) {
  if (const std::string problem = options.Validate(); !problem.empty())
    return InvalidArgumentError("recording writer options: " + problem);
  if (path.empty()) return InvalidArgumentError("recording writer: empty output path");
  std::filesystem::path partial = path;
  partial += std::string(recording_format::kPartialSuffix);
  std::error_code error;
  if (!options.overwrite) {
    for (const auto& existing : {path, partial}) {
      if (std::filesystem::exists(existing, error)) {
        return FailedPreconditionError("recording " + existing.string() +
                                       " already exists: choose another output or remove it");
      }
    }
  }
  const int flags = O_WRONLY | O_CREAT | O_CLOEXEC | (options.overwrite ? O_TRUNC : O_EXCL);
  const int fd = ::open(partial.c_str(), flags, 0644);
  if (fd < 0) return IoError("cannot create " + partial.string() + ": " + ErrnoText(errno));

  std::unique_ptr<RecordingWriter> writer(new RecordingWriter(path, partial, fd, options));
  writer->buffer_.append(reinterpret_cast<const char*>(recording_format::kMagic.data()),
                         recording_format::kMagic.size());
  unsigned char version[4];
  recording_format::PutU32(recording_format::kFormatVersion, version);
  writer->buffer_.append(reinterpret_cast<const char*>(version), 4);
  header.set_format_version(recording_format::kFormatVersion);
  if (!header.SerializeToString(&writer->payload_) ||
      writer->payload_.size() > recording_format::kMaxPayloadBytes) {
    return InvalidArgumentError("recording header of " + path.string() + " cannot be serialised");
  }
  writer->BufferFrame(writer->payload_);
  // The header goes to disk at once: a recording that crashes early is still identifiable.
  RQF_RETURN_IF_ERROR(writer->WriteOut());
  return writer;
}

RecordingWriter::RecordingWriter(std::filesystem::path path, std::filesystem::path partial_path, int fd,
                                 const RecordingWriterOptions& options)
    : path_(std::move(path)), partial_path_(std::move(partial_path)), fd_(fd), options_(options) {}

RecordingWriter::~RecordingWriter() {
  if (fd_ >= 0) {
    if (failed_.ok()) (void)WriteOut();
    ::close(fd_);
  }
}

void RecordingWriter::BufferFrame(const std::string& payload) {
  const auto header = recording_format::FrameHeader(uint32_t(payload.size()),
                                                    recording_format::Crc32(payload.data(), payload.size()));
  buffer_.append(reinterpret_cast<const char*>(header.data()), header.size());
  buffer_.append(payload);
}

Status RecordingWriter::WriteOut() {
  if (!failed_.ok()) return failed_;
  size_t done = 0;
  while (done < buffer_.size()) {
    const ssize_t n = ::write(fd_, buffer_.data() + done, buffer_.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      failed_ = IoError("writing " + partial_path_.string() + " at byte " +
                        std::to_string(bytes_written_ + done) + ": " + ErrnoText(errno));
      return failed_;
    }
    done += size_t(n);
  }
  bytes_written_ += buffer_.size();
  buffer_.clear();
  last_write_out_ = std::chrono::steady_clock::now();
  return Status::Ok();
}

Status RecordingWriter::Append(const recording::Record& record) {
  if (closed_) return FailedPreconditionError("recording " + path_.string() + " is closed");
  if (!failed_.ok()) return failed_;
  if (record.payload_case() == recording::Record::PAYLOAD_NOT_SET)
    return InvalidArgumentError("a record without a payload cannot be recorded");
  if (!record.SerializeToString(&payload_)) return InvalidArgumentError("a record cannot be serialised");
  if (payload_.size() > recording_format::kMaxPayloadBytes) {
    return InvalidArgumentError("a record of " + std::to_string(payload_.size()) + " bytes exceeds the " +
                                std::to_string(recording_format::kMaxPayloadBytes) + "-byte frame limit");
  }
  BufferFrame(payload_);
  ++records_;
  if (buffer_.size() >= options_.flush_bytes) return WriteOut();
  return MaybeFlush();
}

Status RecordingWriter::MaybeFlush() {
  if (closed_) return Status::Ok();
  if (std::chrono::steady_clock::now() - last_write_out_ >= options_.flush_interval) return WriteOut();
  return failed_;
}

Status RecordingWriter::Flush() {
  if (closed_) return Status::Ok();
  return WriteOut();
}

Status RecordingWriter::Close() {
  if (closed_) return FailedPreconditionError("recording " + path_.string() + " is already closed");
  closed_ = true;
  BufferFrame(std::string());  // the end marker
  Status status = WriteOut();
  if (status.ok() && options_.sync_on_close && ::fsync(fd_) != 0)
    status = IoError("fsync of " + partial_path_.string() + ": " + ErrnoText(errno));
  if (::close(fd_) != 0 && status.ok())
    status = IoError("closing " + partial_path_.string() + ": " + ErrnoText(errno));
  fd_ = -1;
  if (!status.ok()) return status;
  std::error_code error;
  std::filesystem::rename(partial_path_, path_, error);
  if (error) {
    return IoError("renaming " + partial_path_.string() + " to " + path_.string() + ": " + error.message());
  }
  return Status::Ok();
}

}  // namespace rqf
