// RecordingWriter: streams one recording to disk in the layout of recording_format.h. The file is written
// as "<path>.partial" and renamed to <path> only by a clean Close(), so a file at <path> is always complete;
// after a crash the .partial file is readable up to its last flushed frame (RecordingReader).
//
// Memory is bounded: frames wait in one buffer that is written out when it holds flush_bytes or when
// flush_interval has passed since the last write-out (checked at each Append and by MaybeFlush), so at
// most one flush_interval of records is lost in a crash.
//
// Thread safety: none; one thread owns a writer.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>

#include "common/status.h"
#include "idl/recording.pb.h"

namespace rqf {

struct RecordingWriterOptions {
  // Buffered bytes that trigger a write-out. Larger = fewer system calls, more memory and more data at risk
  // in a crash. Default 1 MiB.
  size_t flush_bytes = size_t{1} << 20;
  // Longest time a record waits in memory (checked when a record is appended or MaybeFlush is called).
  // Default 1 s.
  std::chrono::milliseconds flush_interval{1000};
  // false: Open fails if <path> or <path>.partial exists. true: both are replaced.
  bool overwrite = false;
  // true: Close() calls fsync before the rename, so a clean close survives a power loss. Default true.
  bool sync_on_close = true;

  // Empty if valid, else a message naming the field.
  std::string Validate() const;
};

class RecordingWriter {
 public:
  // Creates <path>.partial and writes the file header and `header` (its format_version is set to
  // recording_format::kFormatVersion). Errors: bad options (kInvalidArgument), the file exists
  // (kFailedPrecondition), it cannot be created (kIoError).
  static StatusOr<std::unique_ptr<RecordingWriter>> Open(const std::filesystem::path& path,
                                                         recording::RecordingHeader header,
                                                         const RecordingWriterOptions& options = {});

  // Leaves an unclosed recording as <path>.partial, with everything appended so far written out.
  ~RecordingWriter();
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  // Appends one record. kInvalidArgument if it has no payload or serialises to more than
  // recording_format::kMaxPayloadBytes; kIoError if a write-out fails (the writer is then unusable).
  // REQUIRES: not closed.
  Status Append(const recording::Record& record);

  // Writes out the buffer if flush_interval has passed since the last write-out.
  Status MaybeFlush();
  // Writes out the buffer now (no fsync).
  Status Flush();

  // Appends the end marker, writes everything out, syncs (if configured) and renames <path>.partial to
  // <path>. After it (whatever the result) the writer accepts nothing more.
  Status Close();

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& partial_path() const { return partial_path_; }
  // Records appended (the header not counted).
  int64_t records() const { return records_; }
  // Bytes of the file so far, buffered ones included.
  uint64_t bytes() const { return bytes_written_ + buffer_.size(); }
  bool closed() const { return closed_; }

 private:
  RecordingWriter(std::filesystem::path path, std::filesystem::path partial_path, int fd,
                  const RecordingWriterOptions& options);
  void BufferFrame(const std::string& payload);
  Status WriteOut();

  const std::filesystem::path path_;
  const std::filesystem::path partial_path_;
  int fd_ = -1;
  const RecordingWriterOptions options_;
  std::string buffer_;   // frames not yet written to the file
  std::string payload_;  // reused serialisation buffer
  uint64_t bytes_written_ = 0;
  int64_t records_ = 0;
  bool closed_ = false;
  Status failed_;  // the first write-out error; the writer is unusable after one
  std::chrono::steady_clock::time_point last_write_out_ = std::chrono::steady_clock::now();
};

}  // namespace rqf
