// The checksum and frame header of the recording format (tools/record/recording_format.h), against the
// published CRC-32 check values, so that another implementation that follows the header comment agrees.
#include "tools/record/recording_format.h"

#include <cstring>
#include <string>

#include <gtest/gtest.h>

namespace rqf::recording_format {
namespace {

TEST(RecordingFormatTest, Crc32MatchesTheStandardCheckValue) {
  const std::string check = "123456789";
  EXPECT_EQ(Crc32(check.data(), check.size()), 0xCBF43926u);
  EXPECT_EQ(Crc32(nullptr, 0), 0u);
  const std::string fox = "The quick brown fox jumps over the lazy dog";
  EXPECT_EQ(Crc32(fox.data(), fox.size()), 0x414FA339u);
}

TEST(RecordingFormatTest, Crc32ContinuesAcrossPieces) {
  const std::string text = "relational q-functionals";
  const uint32_t whole = Crc32(text.data(), text.size());
  for (size_t cut = 0; cut <= text.size(); ++cut) {
    EXPECT_EQ(Crc32(text.data() + cut, text.size() - cut, Crc32(text.data(), cut)), whole) << "cut " << cut;
  }
}

TEST(RecordingFormatTest, FrameHeaderIsLittleEndianLengthItsChecksumAndThePayloadChecksum) {
  const auto header = FrameHeader(0x01020304u, 0xA1B2C3D4u);
  const unsigned char length[4] = {0x04, 0x03, 0x02, 0x01};
  EXPECT_EQ(std::memcmp(header.data(), length, 4), 0);
  EXPECT_EQ(GetU32(header.data() + 4), Crc32(length, 4));
  const unsigned char payload_crc[4] = {0xD4, 0xC3, 0xB2, 0xA1};
  EXPECT_EQ(std::memcmp(header.data() + 8, payload_crc, 4), 0);
}

TEST(RecordingFormatTest, EndMarkerIsAnEmptyFrame) {
  const auto marker = FrameHeader(0, Crc32(nullptr, 0));
  const unsigned char zeros[4] = {0, 0, 0, 0};
  EXPECT_EQ(GetU32(marker.data()), 0u);
  EXPECT_EQ(GetU32(marker.data() + 4), Crc32(zeros, 4));
  EXPECT_EQ(GetU32(marker.data() + 8), 0u);
}

}  // namespace
}  // namespace rqf::recording_format
