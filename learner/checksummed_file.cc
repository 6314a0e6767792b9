#include "learner/checksummed_file.h"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <cstdio>

namespace rqf {
namespace {

constexpr std::array<unsigned char, 8> kMagic = {0x00, 'R', 'Q', 'F', 'C', 'R', 'C', 0x0A};

uint32_t Crc32(const void* data, size_t size) {
  // zlib's length is a uInt: feed large payloads in pieces.
  uLong crc = crc32(0L, Z_NULL, 0);
  const auto* bytes = static_cast<const Bytef*>(data);
  while (size > 0) {
    const uInt piece = size > (1u << 30) ? (1u << 30) : uInt(size);
    crc = crc32(crc, bytes, piece);
    bytes += piece;
    size -= piece;
  }
  return uint32_t(crc);
}

void PutLittleEndian(uint64_t value, int bytes, char* out) {
  for (int i = 0; i < bytes; ++i) out[i] = char((value >> (8 * i)) & 0xFF);
}

uint64_t GetLittleEndian(const char* in, int bytes) {
  uint64_t value = 0;
  for (int i = 0; i < bytes; ++i) value |= uint64_t(uint8_t(in[i])) << (8 * i);
  return value;
}

std::string Hex(uint32_t value) {
  char text[16];
  std::snprintf(text, sizeof(text), "0x%08x", value);
  return text;
}

}  // namespace

std::string FrameWithChecksum(std::string_view payload) {
  std::string bytes(kChecksummedHeaderBytes, '\0');
  std::copy(kMagic.begin(), kMagic.end(), bytes.begin());
  PutLittleEndian(payload.size(), 8, bytes.data() + 8);
  PutLittleEndian(Crc32(payload.data(), payload.size()), 4, bytes.data() + 16);
  PutLittleEndian(Crc32(bytes.data(), 20), 4, bytes.data() + 20);
  bytes.append(payload);
  return bytes;
}

StatusOr<CheckedPayload> UnframeChecksummed(std::string bytes) {
  const bool magic_tail =
      bytes.size() >= kMagic.size() && std::equal(kMagic.begin() + 1, kMagic.end(), bytes.begin() + 1,
                                                  [](unsigned char m, char b) { return m == uint8_t(b); });
  const bool framed = !bytes.empty() && bytes[0] == '\0';
  if (!framed && !magic_tail) return CheckedPayload{std::move(bytes), /*verified=*/false};
  if (!framed) return DataLossError("the checksum header's first byte is damaged");
  if (bytes.size() < kChecksummedHeaderBytes) {
    return DataLossError("the file holds " + std::to_string(bytes.size()) + " bytes, less than the " +
                         std::to_string(kChecksummedHeaderBytes) + "-byte checksum header (truncated)");
  }
  if (!magic_tail) return DataLossError("the checksum header's magic is damaged");
  const uint32_t header_crc = uint32_t(GetLittleEndian(bytes.data() + 20, 4));
  if (Crc32(bytes.data(), 20) != header_crc) {
    return DataLossError("the checksum header is damaged (its CRC-32 is " + Hex(Crc32(bytes.data(), 20)) +
                         ", it records " + Hex(header_crc) + ")");
  }
  const uint64_t length = GetLittleEndian(bytes.data() + 8, 8);
  const uint64_t held = bytes.size() - kChecksummedHeaderBytes;
  if (held < length) {
    return DataLossError("the file holds " + std::to_string(held) + " of its " + std::to_string(length) +
                         " payload bytes (truncated)");
  }
  if (held > length) {
    return DataLossError(std::to_string(held - length) + " bytes follow the " + std::to_string(length) +
                         "-byte payload");
  }
  const uint32_t stored = uint32_t(GetLittleEndian(bytes.data() + 16, 4));
  const uint32_t computed = Crc32(bytes.data() + kChecksummedHeaderBytes, length);
  if (stored != computed) {
    return DataLossError("checksum mismatch: the CRC-32 of the " + std::to_string(length) +
                         " payload bytes is " + Hex(computed) + ", the file records " + Hex(stored));
  }
  bytes.erase(0, kChecksummedHeaderBytes);
  return CheckedPayload{std::move(bytes), /*verified=*/true};
}

}  // namespace rqf
