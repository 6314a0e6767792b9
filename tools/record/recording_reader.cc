#include "tools/record/recording_reader.h"

#include <cerrno>
#include <cinttypes>
#include <cstring>
#include <utility>

#include "tools/record/recording_format.h"

namespace rqf {
namespace {

namespace fmt = recording_format;

std::string Hex32(uint32_t value) {
  char text[16];
  std::snprintf(text, sizeof(text), "0x%08" PRIx32, value);
  return text;
}

std::string HexBytes(const unsigned char* bytes, size_t size) {
  std::string text;
  char byte[4];
  for (size_t i = 0; i < size; ++i) {
    std::snprintf(byte, sizeof(byte), "%02x", bytes[i]);
    if (i > 0) text += ' ';
    text += byte;
  }
  return text;
}

}  // namespace

RecordingReader::RecordingReader(std::filesystem::path path, std::FILE* file)
    : path_(std::move(path)), file_(file) {}

RecordingReader::~RecordingReader() {
  if (file_ != nullptr) std::fclose(file_);
}

Status RecordingReader::Error(StatusCode code, uint64_t offset, const std::string& what) const {
  return Status(code, "recording " + path_.string() + ": " + what + " at byte " + std::to_string(offset));
}

size_t RecordingReader::ReadBytes(void* out, size_t size) {
  return size == 0 ? 0 : std::fread(out, 1, size, file_);
}

StatusOr<std::unique_ptr<RecordingReader>> RecordingReader::Open(const std::filesystem::path& path) {
  std::error_code error;
  if (!std::filesystem::exists(path, error))
    return NotFoundError("recording " + path.string() + " not found");
  std::FILE* file = std::fopen(path.c_str(), "rb");
  if (file == nullptr) return IoError("cannot open recording " + path.string() + ": " + std::strerror(errno));
  std::unique_ptr<RecordingReader> reader(new RecordingReader(path, file));

  unsigned char file_header[fmt::kFileHeaderBytes];
  const size_t got = reader->ReadBytes(file_header, sizeof(file_header));
  if (std::ferror(file)) return IoError("reading recording " + path.string() + ": " + std::strerror(errno));
  const size_t magic_got = std::min(got, fmt::kMagic.size());
  if (magic_got < fmt::kMagic.size() ||
      std::memcmp(file_header, fmt::kMagic.data(), fmt::kMagic.size()) != 0) {
    // A prefix of the magic is a recording cut short; anything else is some other file.
    if (magic_got < fmt::kMagic.size() && magic_got > 0 &&
        std::memcmp(file_header, fmt::kMagic.data(), magic_got) == 0) {
      return reader->Error(StatusCode::kDataLoss, got, "file ends inside the file header");
    }
    return InvalidArgumentError("not an rqf recording: " + path.string() + " starts with [" +
                                HexBytes(file_header, magic_got) + "], a recording with [" +
                                HexBytes(fmt::kMagic.data(), fmt::kMagic.size()) + "] (at byte 0)");
  }
  if (got < fmt::kFileHeaderBytes)
    return reader->Error(StatusCode::kDataLoss, got, "file ends inside the file header");
  const uint32_t version = fmt::GetU32(file_header + 8);
  if (version != fmt::kFormatVersion) {
    return reader->Error(StatusCode::kFailedPrecondition, 8,
                         "format version " + std::to_string(version) + " is unknown (this reader reads " +
                             std::to_string(fmt::kFormatVersion) + ")");
  }
  reader->offset_ = fmt::kFileHeaderBytes;

  const uint64_t header_offset = reader->offset_;
  RQF_ASSIGN_OR_RETURN(const FrameResult result, reader->ReadFrame());
  if (result != FrameResult::kFrame) {
    return reader->Error(StatusCode::kDataLoss, header_offset,
                         "file ends inside the recording header frame (nothing was recorded)");
  }
  if (reader->payload_.empty() || !reader->header_.ParseFromString(reader->payload_))
    return reader->Error(StatusCode::kDataLoss, header_offset, "the recording header frame does not parse");
  if (reader->header_.format_version() != version) {
    return reader->Error(StatusCode::kDataLoss, header_offset,
                         "the recording header says format version " +
                             std::to_string(reader->header_.format_version()) + ", the file header " +
                             std::to_string(version));
  }
  return reader;
}

StatusOr<RecordingReader::FrameResult> RecordingReader::ReadFrame() {
  const uint64_t start = offset_;
  unsigned char header[fmt::kFrameHeaderBytes];
  const size_t got = ReadBytes(header, sizeof(header));
  if (std::ferror(file_))
    return Error(StatusCode::kIoError, start, std::string("read error: ") + std::strerror(errno));
  if (got == 0) return FrameResult::kEndOfFile;
  if (got < sizeof(header)) return FrameResult::kTruncated;
  const uint32_t size = fmt::GetU32(header);
  const uint32_t size_crc = fmt::GetU32(header + 4);
  const uint32_t payload_crc = fmt::GetU32(header + 8);
  if (fmt::Crc32(header, 4) != size_crc) {
    return Error(StatusCode::kDataLoss, start,
                 "frame length checksum " + Hex32(size_crc) + " does not match its length bytes (" +
                     Hex32(fmt::Crc32(header, 4)) + "): corrupt frame");
  }
  if (size > fmt::kMaxPayloadBytes) {
    return Error(StatusCode::kDataLoss, start,
                 "frame length " + std::to_string(size) + " exceeds the limit of " +
                     std::to_string(fmt::kMaxPayloadBytes) + " bytes");
  }
  payload_.resize(size);
  const size_t payload_got = ReadBytes(payload_.data(), size);
  if (std::ferror(file_))
    return Error(StatusCode::kIoError, start, std::string("read error: ") + std::strerror(errno));
  if (payload_got < size) return FrameResult::kTruncated;
  const uint32_t actual = fmt::Crc32(payload_.data(), size);
  if (actual != payload_crc) {
    return Error(StatusCode::kDataLoss, start,
                 "payload checksum " + Hex32(actual) + " of the " + std::to_string(size) +
                     "-byte frame does not match the stored " + Hex32(payload_crc) + ": corrupt frame");
  }
  offset_ = start + fmt::kFrameHeaderBytes + size;
  return FrameResult::kFrame;
}

StatusOr<bool> RecordingReader::Next(recording::Record* record) {
  if (!failed_.ok()) return failed_;
  if (ended_) return false;
  const uint64_t start = offset_;
  StatusOr<FrameResult> result = ReadFrame();
  if (!result.ok()) {
    failed_ = result.status();
    return failed_;
  }
  switch (*result) {
    case FrameResult::kEndOfFile:
      ended_ = true;
      return false;
    case FrameResult::kTruncated:
      ended_ = true;
      truncated_tail_ = true;
      tail_offset_ = start;
      return false;
    case FrameResult::kFrame:
      break;
  }
  if (payload_.empty()) {
    // The end marker; nothing may follow it.
    unsigned char extra;
    if (ReadBytes(&extra, 1) != 0) {
      failed_ = Error(StatusCode::kDataLoss, offset_, "bytes follow the end marker");
      return failed_;
    }
    ended_ = true;
    closed_cleanly_ = true;
    return false;
  }
  record->Clear();
  if (!record->ParseFromString(payload_)) {
    failed_ = Error(StatusCode::kDataLoss, start, "the record frame does not parse");
    return failed_;
  }
  if (record->payload_case() == recording::Record::PAYLOAD_NOT_SET) {
    failed_ =
        Error(StatusCode::kDataLoss, start, "the record frame holds no transitions, episode or control");
    return failed_;
  }
  ++records_read_;
  return true;
}

}  // namespace rqf
