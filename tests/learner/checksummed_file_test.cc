// The checksum frame of checkpoint files (learner/checksummed_file.h): a whole file gives its payload back,
// any damage is reported with what it is, and a file of the format before checksums is read unverified.
#include "learner/checksummed_file.h"

#include <string>

#include <gtest/gtest.h>

namespace rqf {
namespace {

uint32_t U32At(const std::string& bytes, size_t offset) {
  uint32_t value = 0;
  for (int i = 0; i < 4; ++i) value |= uint32_t(uint8_t(bytes[offset + i])) << (8 * i);
  return value;
}

std::string Payload() {
  std::string payload;
  for (int i = 0; i < 1000; ++i) payload.push_back(char(i * 7 + 1));
  return payload;
}

TEST(ChecksummedFileTest, AWholeFileGivesItsPayloadBackVerified) {
  const std::string framed = FrameWithChecksum(Payload());
  EXPECT_EQ(framed.size(), kChecksummedHeaderBytes + 1000);
  auto read = UnframeChecksummed(framed);
  ASSERT_TRUE(read.ok()) << read.status().ToString();
  EXPECT_EQ(read->payload, Payload());
  EXPECT_TRUE(read->verified);
  auto empty = UnframeChecksummed(FrameWithChecksum(""));
  ASSERT_TRUE(empty.ok());
  EXPECT_EQ(empty->payload, "");
}

TEST(ChecksummedFileTest, ThePayloadChecksumIsZlibsCrc32) {
  // The published CRC-32 check value, so that another reader that follows the header comment agrees.
  EXPECT_EQ(U32At(FrameWithChecksum("123456789"), 16), 0xCBF43926u);
  EXPECT_EQ(U32At(FrameWithChecksum("123456789"), 8), 9u);
}

TEST(ChecksummedFileTest, EightFlippedBytesInTheMiddleAreAChecksumMismatch) {
  std::string framed = FrameWithChecksum(Payload());
  for (size_t i = 500; i < 508; ++i) framed[i] = char(~framed[i]);
  auto read = UnframeChecksummed(framed);
  ASSERT_EQ(read.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(read.status().message().find("checksum mismatch"), std::string::npos) << read.status().message();
}

TEST(ChecksummedFileTest, AFileCutShortIsTruncatedWhereverItIsCut) {
  const std::string framed = FrameWithChecksum(Payload());
  for (size_t size : {framed.size() / 3, framed.size() - 1, kChecksummedHeaderBytes, size_t(10)}) {
    auto read = UnframeChecksummed(framed.substr(0, size));
    ASSERT_EQ(read.status().code(), StatusCode::kDataLoss) << size;
    EXPECT_NE(read.status().message().find("truncated"), std::string::npos) << read.status().message();
  }
}

TEST(ChecksummedFileTest, ADamagedHeaderOrBytesAfterThePayloadAreReported) {
  const std::string framed = FrameWithChecksum(Payload());
  std::string length = framed;
  length[9] ^= 0x01;  // the payload length
  EXPECT_NE(UnframeChecksummed(length).status().message().find("header is damaged"), std::string::npos);
  std::string first = framed;
  first[0] = 'x';  // no longer 0, yet the rest of the magic is there: not a file of the older format
  EXPECT_NE(UnframeChecksummed(first).status().message().find("first byte is damaged"), std::string::npos);
  auto longer = UnframeChecksummed(framed + "xy");
  ASSERT_EQ(longer.status().code(), StatusCode::kDataLoss);
  EXPECT_NE(longer.status().message().find("2 bytes follow"), std::string::npos) << longer.status().message();
}

TEST(ChecksummedFileTest, AFileOfTheFormatBeforeChecksumsIsReadUnverified) {
  const std::string bare = "\x08\x01\x12\x03run";  // a serialised protobuf message starts with a tag, never 0
  auto read = UnframeChecksummed(bare);
  ASSERT_TRUE(read.ok());
  EXPECT_EQ(read->payload, bare);
  EXPECT_FALSE(read->verified);
}

}  // namespace
}  // namespace rqf
