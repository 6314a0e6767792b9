// The byte layout of an rqf recording file (rqf-record writes it, rqf-replay reads it), and the checksum
// its frames carry. The payloads are the Protobuf messages of idl/recording.proto; everything around them
// is specified here, byte for byte, so that another implementation can read and write the files.
//
// All integers are unsigned little-endian. Offsets are from the start of the file.
//
//   File header, 12 bytes:
//     [0, 8)   magic: 0x89 'R' 'Q' 'F' 'R' 'E' 'C' 0x0A  (the 0x89 and 0x0A catch text-mode transfers)
//     [8, 12)  u32 format version; this code writes and reads version 1 only (kFormatVersion)
//
//   Then frames, back to back until the end of the file. A frame starting at offset F:
//     [F,      F + 4)      u32 N, the payload length in bytes; N <= kMaxPayloadBytes (64 MiB)
//     [F + 4,  F + 8)      u32 CRC-32 of the 4 length bytes [F, F + 4)
//     [F + 8,  F + 12)     u32 CRC-32 of the N payload bytes
//     [F + 12, F + 12 + N) payload
//   CRC-32 is the IEEE 802.3 / zlib one: reflected polynomial 0xEDB88320, initial value 0xFFFFFFFF, final
//   xor 0xFFFFFFFF (CRC-32 of "123456789" = 0xCBF43926; of zero bytes = 0). The length has a checksum of
//   its own so that a corrupt length is reported as corruption, not mistaken for a file cut short.
//
//   Frame 1 (at offset 12): payload = a serialised rqf.recording.RecordingHeader whose format_version
//   equals the file header's.
//   Frames 2, 3, ...: payload = a serialised rqf.recording.Record with its payload oneof set (a Record
//   with none set serialises to zero bytes at receive_time_ns 0, so an empty Record is never written).
//   End marker: a frame with N = 0 (bytes 00 00 00 00 | CRC-32 of those | 00 00 00 00). The writer appends
//   it when the recording is closed cleanly; nothing may follow it.
//
// Reading a file that was not closed cleanly (the recorder crashed, or is still writing it): the frames
// up to the last complete one are the recording, the reader then reports a clean end with
// closed_cleanly() false, and truncated_tail() true if bytes of an incomplete frame follow. A file cut
// inside its file header or its RecordingHeader frame has no usable content: that is an error.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string_view>

namespace rqf::recording_format {

inline constexpr std::array<unsigned char, 8> kMagic = {0x89, 'R', 'Q', 'F', 'R', 'E', 'C', 0x0A};
inline constexpr uint32_t kFormatVersion = 1;
inline constexpr size_t kFileHeaderBytes = 12;
inline constexpr size_t kFrameHeaderBytes = 12;
// Larger payloads are refused by the writer and reported as corrupt by the reader (a transition batch of
// the Ant 4x2 with 100 steps is ~70 KB; the header with its config a few KB).
inline constexpr uint32_t kMaxPayloadBytes = 64u << 20;
// The conventional file name ending, and the ending of a recording still being written.
inline constexpr std::string_view kFileExtension = ".rqfrec";
inline constexpr std::string_view kPartialSuffix = ".partial";

// CRC-32 (IEEE, as above) of `size` bytes at `data`, continuing from `crc` (0 for a fresh checksum):
// Crc32(b, Crc32(a)) == Crc32(a followed by b).
uint32_t Crc32(const void* data, size_t size, uint32_t crc = 0);

inline void PutU32(uint32_t value, unsigned char* out) {
  for (int i = 0; i < 4; ++i) out[i] = static_cast<unsigned char>(value >> (8 * i));
}
inline uint32_t GetU32(const unsigned char* in) {
  return uint32_t(in[0]) | uint32_t(in[1]) << 8 | uint32_t(in[2]) << 16 | uint32_t(in[3]) << 24;
}

// The 12 bytes of a frame header for a payload of `size` bytes with checksum `payload_crc`.
std::array<unsigned char, kFrameHeaderBytes> FrameHeader(uint32_t size, uint32_t payload_crc);

}  // namespace rqf::recording_format
