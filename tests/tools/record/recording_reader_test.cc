// RecordingReader on damaged files: a recording cut at every byte offset reads up to its last complete
// record and says so; a flipped bit anywhere is an error naming the frame's offset; foreign files and
// unknown versions are refused at open. Never a crash, never a record that was not written.
#include "tools/record/recording_reader.h"

#include <algorithm>
#include <filesystem>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "tests/tools/record/recording_test_files.h"
#include "tools/record/recording_format.h"
#include "tools/record/recording_writer.h"

namespace rqf {
namespace {

namespace fmt = recording_format;

class RecordingReaderTest : public testing::RecordingFilesTest {
 protected:
  void SetUp() override {
    RecordingFilesTest::SetUp();
    records_ = testing::SmallRecords();
    const auto path = dir_ / "good.rqfrec";
    auto writer = RecordingWriter::Open(path, testing::MakeHeader("run-r"));
    ASSERT_TRUE(writer.ok());
    for (const auto& record : records_) ASSERT_TRUE((*writer)->Append(record).ok());
    ASSERT_TRUE((*writer)->Close().ok());
    bytes_ = testing::ReadBytes(path);
    // Frame offsets by walking the length fields: the header frame, the records, the end marker.
    for (size_t at = fmt::kFileHeaderBytes; at < bytes_.size();) {
      frames_.push_back(at);
      at += fmt::kFrameHeaderBytes + fmt::GetU32(reinterpret_cast<const unsigned char*>(bytes_.data()) + at);
    }
    ASSERT_EQ(frames_.size(), records_.size() + 2);
    frames_.push_back(bytes_.size());  // sentinel: the end of the file
  }

  // The frame that holds byte `at` (0 = the header frame, records_.size() + 1 = the end marker).
  size_t FrameOf(size_t at) const {
    size_t frame = 0;
    while (frames_[frame + 1] <= at) ++frame;
    return frame;
  }

  std::filesystem::path Write(const std::string& bytes, const std::string& name = "damaged.rqfrec") {
    const auto path = dir_ / name;
    testing::WriteBytes(path, bytes);
    return path;
  }

  // Reads every record; returns how many matched records_ in order before the end or an error.
  struct ReadResult {
    Status status;
    int64_t records = 0;
    bool all_equal = true;
  };
  ReadResult ReadAll(RecordingReader* reader) const {
    ReadResult result;
    recording::Record record;
    for (int guard = 0; guard < 1000; ++guard) {
      const StatusOr<bool> next = reader->Next(&record);
      if (!next.ok()) {
        result.status = next.status();
        return result;
      }
      if (!*next) return result;
      if (size_t(result.records) >= records_.size() ||
          record.SerializeAsString() != records_[size_t(result.records)].SerializeAsString()) {
        result.all_equal = false;
      }
      ++result.records;
    }
    ADD_FAILURE() << "the reader did not end";
    return result;
  }

  std::vector<recording::Record> records_;
  std::string bytes_;
  std::vector<size_t> frames_;
};

TEST_F(RecordingReaderTest, CutAtEveryByteOffsetReadsUpToTheLastCompleteRecordOrFailsAtOpen) {
  const size_t header_end = frames_[1];
  for (size_t cut = 0; cut <= bytes_.size(); ++cut) {
    SCOPED_TRACE("cut at byte " + std::to_string(cut) + " of " + std::to_string(bytes_.size()));
    const auto path = Write(bytes_.substr(0, cut), "cut.rqfrec.partial");
    auto reader = RecordingReader::Open(path);
    if (cut == 0) {
      ASSERT_FALSE(reader.ok());
      EXPECT_EQ(reader.status().code(), StatusCode::kInvalidArgument);
      continue;
    }
    if (cut < header_end) {
      ASSERT_FALSE(reader.ok());
      EXPECT_EQ(reader.status().code(), StatusCode::kDataLoss) << reader.status().ToString();
      EXPECT_NE(reader.status().message().find("at byte"), std::string::npos);
      continue;
    }
    ASSERT_TRUE(reader.ok()) << reader.status().ToString();
    EXPECT_EQ((*reader)->header().run_id(), "run-r");
    const ReadResult result = ReadAll(reader->get());
    ASSERT_TRUE(result.status.ok()) << result.status.ToString();
    EXPECT_TRUE(result.all_equal);
    // Complete record frames in the prefix: frames 1 .. records_.size() that end at or before the cut.
    int64_t complete = 0;
    for (size_t f = 1; f <= records_.size(); ++f) complete += frames_[f + 1] <= cut;
    EXPECT_EQ(result.records, complete);
    const bool at_boundary = std::find(frames_.begin(), frames_.end(), cut) != frames_.end();
    EXPECT_EQ((*reader)->closed_cleanly(), cut == bytes_.size());
    EXPECT_EQ((*reader)->truncated_tail(), !at_boundary);
    if (!at_boundary) {
      EXPECT_EQ((*reader)->tail_offset(), frames_[FrameOf(cut)]);
    }
  }
}

TEST_F(RecordingReaderTest, FlippedBitAnywhereIsAnErrorNamingTheOffsetOfItsFrame) {
  for (size_t at = 0; at < bytes_.size(); ++at) {
    SCOPED_TRACE("bit flipped in byte " + std::to_string(at));
    std::string damaged = bytes_;
    damaged[at] = char(damaged[at] ^ (1 << (at % 8)));
    auto reader = RecordingReader::Open(Write(damaged));
    if (at < fmt::kMagic.size()) {
      ASSERT_FALSE(reader.ok());
      EXPECT_EQ(reader.status().code(), StatusCode::kInvalidArgument);
      EXPECT_NE(reader.status().message().find("not an rqf recording"), std::string::npos);
      continue;
    }
    if (at < fmt::kFileHeaderBytes) {
      ASSERT_FALSE(reader.ok());
      EXPECT_EQ(reader.status().code(), StatusCode::kFailedPrecondition);
      EXPECT_NE(reader.status().message().find("at byte 8"), std::string::npos);
      continue;
    }
    const size_t frame = FrameOf(at);
    const std::string where = "at byte " + std::to_string(frames_[frame]);
    if (frame == 0) {
      ASSERT_FALSE(reader.ok());
      EXPECT_EQ(reader.status().code(), StatusCode::kDataLoss);
      EXPECT_NE(reader.status().message().find(where), std::string::npos) << reader.status().ToString();
      continue;
    }
    ASSERT_TRUE(reader.ok()) << reader.status().ToString();
    const ReadResult result = ReadAll(reader->get());
    ASSERT_FALSE(result.status.ok()) << "the damage went unnoticed";
    EXPECT_EQ(result.status.code(), StatusCode::kDataLoss);
    EXPECT_NE(result.status.message().find(where), std::string::npos) << result.status.ToString();
    EXPECT_NE(result.status.message().find("checksum"), std::string::npos) << result.status.ToString();
    // Every record before the damaged frame, and none after it.
    EXPECT_EQ(result.records, int64_t(frame) - 1);
    EXPECT_TRUE(result.all_equal);
  }
}

TEST_F(RecordingReaderTest, ErrorRepeatsOnEveryLaterNext) {
  std::string damaged = bytes_;
  damaged[frames_[2] + 20] ^= 0x10;
  auto reader = RecordingReader::Open(Write(damaged));
  ASSERT_TRUE(reader.ok());
  recording::Record record;
  ASSERT_TRUE(*(*reader)->Next(&record));
  const StatusOr<bool> first = (*reader)->Next(&record);
  ASSERT_FALSE(first.ok());
  const StatusOr<bool> again = (*reader)->Next(&record);
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(first.status(), again.status());
}

TEST_F(RecordingReaderTest, ForeignFileIsNotARecording) {
  auto reader = RecordingReader::Open(Write("run { name: \"smoke\" }\n", "config.textproto"));
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(reader.status().message().find("not an rqf recording"), std::string::npos);
  EXPECT_NE(reader.status().message().find("at byte 0"), std::string::npos);
}

TEST_F(RecordingReaderTest, UnknownFormatVersionIsRefusedNamingItsOffset) {
  std::string future = bytes_;
  fmt::PutU32(2, reinterpret_cast<unsigned char*>(future.data()) + 8);
  auto reader = RecordingReader::Open(Write(future));
  ASSERT_FALSE(reader.ok());
  EXPECT_EQ(reader.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(reader.status().message().find("format version 2 is unknown"), std::string::npos)
      << reader.status().ToString();
  EXPECT_NE(reader.status().message().find("at byte 8"), std::string::npos);
}

TEST_F(RecordingReaderTest, MissingFileIsNotFound) {
  EXPECT_EQ(RecordingReader::Open(dir_ / "absent.rqfrec").status().code(), StatusCode::kNotFound);
}

TEST_F(RecordingReaderTest, BytesAfterTheEndMarkerAreDataLoss) {
  auto reader = RecordingReader::Open(Write(bytes_ + "x"));
  ASSERT_TRUE(reader.ok());
  const ReadResult result = ReadAll(reader->get());
  EXPECT_EQ(result.status.code(), StatusCode::kDataLoss);
  EXPECT_NE(result.status.message().find("follow the end marker at byte " + std::to_string(bytes_.size())),
            std::string::npos)
      << result.status.ToString();
  EXPECT_EQ(result.records, int64_t(records_.size()));
}

TEST_F(RecordingReaderTest, FrameWithValidChecksumsButForeignPayloadIsDataLoss) {
  // An unclosed recording (no end marker) followed by a well-framed payload that is no Record.
  std::string bytes = bytes_.substr(0, frames_[records_.size() + 1]);
  const std::string garbage = "\xff\xff\xff";
  const auto header = fmt::FrameHeader(uint32_t(garbage.size()), fmt::Crc32(garbage.data(), garbage.size()));
  bytes.append(reinterpret_cast<const char*>(header.data()), header.size());
  bytes += garbage;
  auto reader = RecordingReader::Open(Write(bytes));
  ASSERT_TRUE(reader.ok());
  const ReadResult result = ReadAll(reader->get());
  EXPECT_EQ(result.status.code(), StatusCode::kDataLoss);
  EXPECT_NE(
      result.status.message().find("does not parse at byte " + std::to_string(frames_[records_.size() + 1])),
      std::string::npos)
      << result.status.ToString();
}

TEST_F(RecordingReaderTest, OversizedFrameLengthIsDataLossNotAnAllocation) {
  std::string bytes = bytes_.substr(0, frames_[records_.size() + 1]);
  const auto header = fmt::FrameHeader(0xFFFFFFF0u, 0);
  bytes.append(reinterpret_cast<const char*>(header.data()), header.size());
  auto reader = RecordingReader::Open(Write(bytes));
  ASSERT_TRUE(reader.ok());
  const ReadResult result = ReadAll(reader->get());
  EXPECT_EQ(result.status.code(), StatusCode::kDataLoss);
  EXPECT_NE(result.status.message().find("exceeds the limit"), std::string::npos) << result.status.ToString();
}

}  // namespace
}  // namespace rqf
