#include "tools/record/recording_format.h"

namespace rqf::recording_format {
namespace {

// One entry per byte value: the CRC register after shifting that byte through the reflected polynomial.
constexpr std::array<uint32_t, 256> MakeCrcTable() {
  std::array<uint32_t, 256> table{};
  for (uint32_t i = 0; i < 256; ++i) {
    uint32_t c = i;
    for (int bit = 0; bit < 8; ++bit) c = (c & 1u) ? (0xEDB88320u ^ (c >> 1)) : (c >> 1);
    table[i] = c;
  }
  return table;
}

constexpr std::array<uint32_t, 256> kCrcTable = MakeCrcTable();

}  // namespace

uint32_t Crc32(const void* data, size_t size, uint32_t crc) {
  const auto* bytes = static_cast<const unsigned char*>(data);
  uint32_t c = crc ^ 0xFFFFFFFFu;
  for (size_t i = 0; i < size; ++i) c = kCrcTable[(c ^ bytes[i]) & 0xFFu] ^ (c >> 8);
  return c ^ 0xFFFFFFFFu;
}

std::array<unsigned char, kFrameHeaderBytes> FrameHeader(uint32_t size, uint32_t payload_crc) {
  std::array<unsigned char, kFrameHeaderBytes> header{};
  PutU32(size, header.data());
  PutU32(Crc32(header.data(), 4), header.data() + 4);
  PutU32(payload_crc, header.data() + 8);
  return header;
}

}  // namespace rqf::recording_format
