// RecordingReader: reads a recording (recording_format.h) frame by frame, checking every checksum, so that
// what it returns is exactly what was recorded, or an error that names the byte offset at fault.
//
// Results, by what the file holds:
//   - not a recording (wrong magic, or shorter than the magic): Open fails, kInvalidArgument;
//   - a format version this code does not know: Open fails, kFailedPrecondition;
//   - cut inside the file header or the RecordingHeader frame: Open fails, kDataLoss;
//   - a checksum mismatch, an oversized length, an unparsable payload, a Record without payload, or bytes
//     after the end marker: Next fails, kDataLoss, "... at byte F" with F the offset of the bad frame;
//   - cut inside a later frame (a crashed recording): Next ends cleanly (false) after the last complete
//     record, with truncated_tail() true and tail_offset() the offset of the incomplete frame;
//   - no end marker (cut exactly between frames): Next ends cleanly, truncated_tail() false,
//     closed_cleanly() false.
// After an error, Next keeps returning it.
//
// Thread safety: none; one thread owns a reader.
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "common/status.h"
#include "idl/recording.pb.h"

namespace rqf {

class RecordingReader {
 public:
  // Opens `path` and reads its file header and RecordingHeader. kNotFound if it does not exist.
  static StatusOr<std::unique_ptr<RecordingReader>> Open(const std::filesystem::path& path);
  ~RecordingReader();
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;

  const recording::RecordingHeader& header() const { return header_; }

  // Reads the next record into *record: true if one was read, false at the end of the recording (see the
  // class comment for how an unclosed file ends), or a kDataLoss error naming the offset.
  StatusOr<bool> Next(recording::Record* record);

  // Valid once Next returned false.
  bool closed_cleanly() const { return closed_cleanly_; }  // the end marker was read
  bool truncated_tail() const { return truncated_tail_; }  // an incomplete frame follows the last record
  uint64_t tail_offset() const { return tail_offset_; }    // where that incomplete frame starts

  // Offset of the next frame to read.
  uint64_t offset() const { return offset_; }
  int64_t records_read() const { return records_read_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  RecordingReader(std::filesystem::path path, std::FILE* file);
  // Reads up to `size` bytes into `out`; returns how many (fewer only at the end of the file).
  size_t ReadBytes(void* out, size_t size);
  Status Error(StatusCode code, uint64_t offset, const std::string& what) const;
  enum class FrameResult { kFrame, kEndOfFile, kTruncated };
  // Reads the frame at offset_ into payload_ (advancing offset_ past it on success).
  StatusOr<FrameResult> ReadFrame();

  const std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  recording::RecordingHeader header_;
  std::string payload_;
  uint64_t offset_ = 0;
  int64_t records_read_ = 0;
  bool ended_ = false;
  bool closed_cleanly_ = false;
  bool truncated_tail_ = false;
  uint64_t tail_offset_ = 0;
  Status failed_;
};

}  // namespace rqf
