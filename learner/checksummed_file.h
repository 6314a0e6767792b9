// The frame around every checkpoint file's bytes (the Checkpoint, its sidecar, a phase's policy file): the
// payload's length and CRC-32, so that a reader tells a whole file from one with flipped bytes or cut short,
// and says which, instead of loading corrupt weights or failing on a parse error.
//
// Layout (all integers unsigned little-endian; offsets from the start of the file):
//   [0, 8)        magic 00 'R' 'Q' 'F' 'C' 'R' 'C' 0A
//   [8, 16)       u64 N, the payload length in bytes
//   [16, 20)      u32 CRC-32 of the N payload bytes
//   [20, 24)      u32 CRC-32 of the 20 bytes [0, 20): a corrupt length is reported as corruption, not as a
//                 file cut short
//   [24, 24 + N)  payload (a serialised protobuf message); nothing follows it
// CRC-32 is zlib's crc32() (IEEE 802.3: reflected polynomial 0xEDB88320; of "123456789" = 0xCBF43926).
//
// A file without the frame is of the format before checksums (a bare serialised message). No protobuf
// message starts with a 0 byte (field number 0 does not exist), so the first byte tells the two apart;
// such a file is read unverified, and one whose bytes 1..7 are the magic's is a frame with a damaged first
// byte, not a bare message.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "common/status.h"

namespace rqf {

inline constexpr size_t kChecksummedHeaderBytes = 24;

// The file's bytes for `payload`.
std::string FrameWithChecksum(std::string_view payload);

struct CheckedPayload {
  std::string payload;
  bool verified = false;  // false: a file of the format before checksums, taken as it is
};

// The payload of a file's `bytes`. kDataLoss, saying why (a checksum that does not match, the bytes of a
// payload cut short, bytes after it, a damaged header), if the frame is there but the payload is not whole.
StatusOr<CheckedPayload> UnframeChecksummed(std::string bytes);

}  // namespace rqf
