// Atomic file replacement: a reader, or a crash at any instant, sees either the previous file or the
// complete new one, never a partial file. Used for resolved configs, checkpoints and CSV snapshots.
//
// How: the data goes to a temporary file in the target's own folder (a rename is atomic only within one
// file system), which is fsync'ed, closed and renamed over the target; then the folder is fsync'ed so that
// the rename itself survives a power cut. A crash before the rename leaves the old file intact and at most
// one temporary named ".<name>.tmp-XXXXXX" behind, which RemoveAbandonedTempFiles() deletes.
//
// Thread safety: distinct writers may run concurrently (each has its own temporary file). Two writers
// committing to the same path concurrently leave one of the two complete files.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>

#include "common/status.h"

namespace rqf {

// True iff `status` is a write that failed because the file system is full (ENOSPC, or EDQUOT: a quota): an
// error no retry cures until space is freed. Recognised by the system's message for the errno, which every
// kIoError of this project's writers carries (WriteFileAtomically, AtomicFileWriter, CsvWriter).
bool IsDiskFull(const Status& status);

// Bytes that an unprivileged writer may still put on the file system holding `path` (statvfs); -1 if unknown.
int64_t FreeBytes(const std::filesystem::path& path);

// Replaces `path` with `contents` atomically (see above). The folder must exist.
// Errors: kIoError naming the path and the failing system call.
Status WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

// Streams a large file into place in pieces: Open, Append as often as needed, Commit. Destroying or
// abandoning a writer that was not committed removes its temporary file and leaves `path` untouched.
class AtomicFileWriter {
 public:
  // Creates the temporary file next to `path`. The folder must exist.
  static StatusOr<AtomicFileWriter> Open(const std::filesystem::path& path);

  AtomicFileWriter(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter& operator=(AtomicFileWriter&& other) noexcept;
  AtomicFileWriter(const AtomicFileWriter&) = delete;
  AtomicFileWriter& operator=(const AtomicFileWriter&) = delete;
  ~AtomicFileWriter();

  // Appends bytes to the temporary file. REQUIRES: not committed or abandoned.
  Status Append(std::string_view data);

  // Makes the appended bytes the contents of `path` (fsync, rename, fsync of the folder). After Commit,
  // successful or not, the writer is finished; on error the temporary file is removed and `path` is as
  // it was.
  Status Commit();

  // Drops the temporary file; `path` is untouched. Idempotent.
  void Abandon();

  const std::filesystem::path& path() const { return path_; }
  const std::filesystem::path& temp_path() const { return temp_path_; }

 private:
  AtomicFileWriter(std::filesystem::path path, std::filesystem::path temp_path, int fd)
      : path_(std::move(path)), temp_path_(std::move(temp_path)), fd_(fd) {}

  std::filesystem::path path_;
  std::filesystem::path temp_path_;
  int fd_ = -1;  // -1 once committed or abandoned
};

// True iff `file_name` (a name, not a path) has the shape of an AtomicFileWriter temporary.
bool IsAtomicTempFileName(std::string_view file_name);

// Deletes the temporaries that crashed writers left in `dir` (not recursive); returns how many.
// Call it only when no writer is active in `dir`, e.g. when a run is resumed.
StatusOr<int> RemoveAbandonedTempFiles(const std::filesystem::path& dir);

}  // namespace rqf
