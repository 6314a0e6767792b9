// RecordingWriter: a recording is <path>.partial until a clean Close renames it, memory is bounded by the
// flush policy, and what it writes the reader gives back exactly.
#include "tools/record/recording_writer.h"

#include <chrono>
#include <filesystem>
#include <thread>

#include <gtest/gtest.h>

#include "tests/tools/record/recording_test_files.h"
#include "tools/record/recording_format.h"
#include "tools/record/recording_reader.h"

namespace rqf {
namespace {

using testing::RecordingFilesTest;

class RecordingWriterTest : public RecordingFilesTest {};

TEST_F(RecordingWriterTest, RoundTripsTheHeaderAndEveryRecordTypeInOrder) {
  const auto path = dir_ / "small.rqfrec";
  const auto records = testing::SmallRecords();
  {
    auto writer = RecordingWriter::Open(path, testing::MakeHeader("run-a"));
    ASSERT_TRUE(writer.ok()) << writer.status().ToString();
    for (const auto& record : records) ASSERT_TRUE((*writer)->Append(record).ok());
    EXPECT_EQ((*writer)->records(), int64_t(records.size()));
    ASSERT_TRUE((*writer)->Close().ok());
    EXPECT_EQ((*writer)->bytes(), std::filesystem::file_size(path));
  }
  EXPECT_FALSE(std::filesystem::exists(dir_ / "small.rqfrec.partial"));

  auto reader = RecordingReader::Open(path);
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  recording::RecordingHeader expected_header = testing::MakeHeader("run-a");
  expected_header.set_format_version(recording_format::kFormatVersion);
  EXPECT_EQ((*reader)->header().SerializeAsString(), expected_header.SerializeAsString());
  recording::Record record;
  for (size_t i = 0; i < records.size(); ++i) {
    const StatusOr<bool> next = (*reader)->Next(&record);
    ASSERT_TRUE(next.ok()) << next.status().ToString();
    ASSERT_TRUE(*next) << "record " << i;
    EXPECT_EQ(record.SerializeAsString(), records[i].SerializeAsString()) << "record " << i;
  }
  const StatusOr<bool> end = (*reader)->Next(&record);
  ASSERT_TRUE(end.ok());
  EXPECT_FALSE(*end);
  EXPECT_TRUE((*reader)->closed_cleanly());
  EXPECT_FALSE((*reader)->truncated_tail());
  EXPECT_EQ((*reader)->records_read(), int64_t(records.size()));
  // The end stays the end.
  EXPECT_FALSE(*(*reader)->Next(&record));
}

TEST_F(RecordingWriterTest, RecordedSamplesConvertBackToTheWireSamples) {
  const auto path = dir_ / "samples.rqfrec";
  auto writer = RecordingWriter::Open(path, testing::MakeHeader("run-b"));
  ASSERT_TRUE(writer.ok());
  recording::Record record;
  *record.mutable_transitions() = ToRecording(testing::MakeBatch(3, 10));
  ASSERT_TRUE((*writer)->Append(record).ok());
  *record.mutable_episode() = ToRecording(testing::MakeEpisode(3));
  ASSERT_TRUE((*writer)->Append(record).ok());
  *record.mutable_control() = ToRecording(testing::MakeControl(3));
  ASSERT_TRUE((*writer)->Append(record).ok());
  ASSERT_TRUE((*writer)->Close().ok());

  auto reader = RecordingReader::Open(path);
  ASSERT_TRUE(reader.ok());
  ASSERT_TRUE(*(*reader)->Next(&record));
  EXPECT_TRUE(testing::SameBits(*FromRecording(record.transitions()), testing::MakeBatch(3, 10)));
  ASSERT_TRUE(*(*reader)->Next(&record));
  EXPECT_TRUE(testing::SameBits(*FromRecording(record.episode()), testing::MakeEpisode(3)));
  ASSERT_TRUE(*(*reader)->Next(&record));
  EXPECT_TRUE(testing::SameBits(*FromRecording(record.control()), testing::MakeControl(3)));
}

TEST_F(RecordingWriterTest, AnUnclosedRecordingStaysPartialAndReadsUpToItsLastRecord) {
  const auto path = dir_ / "crashed.rqfrec";
  const auto records = testing::SmallRecords();
  {
    auto writer = RecordingWriter::Open(path, testing::MakeHeader("run-c"));
    ASSERT_TRUE(writer.ok());
    for (const auto& record : records) ASSERT_TRUE((*writer)->Append(record).ok());
  }  // destroyed without Close, as in a crash after the last write-out
  EXPECT_FALSE(std::filesystem::exists(path));
  auto reader = RecordingReader::Open(dir_ / "crashed.rqfrec.partial");
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  recording::Record record;
  int64_t read = 0;
  for (StatusOr<bool> next = (*reader)->Next(&record); next.ok() && *next; next = (*reader)->Next(&record))
    ++read;
  EXPECT_EQ(read, int64_t(records.size()));
  EXPECT_FALSE((*reader)->closed_cleanly());
  EXPECT_FALSE((*reader)->truncated_tail());
}

TEST_F(RecordingWriterTest, BufferIsWrittenOutOnceItHoldsFlushBytes) {
  const auto path = dir_ / "bounded.rqfrec";
  RecordingWriterOptions options;
  options.flush_bytes = 64 * 1024;
  options.flush_interval = std::chrono::hours(1);
  auto writer = RecordingWriter::Open(path, testing::MakeHeader("run-d"), options);
  ASSERT_TRUE(writer.ok());
  const auto partial = (*writer)->partial_path();
  recording::Record record;
  *record.mutable_transitions() = ToRecording(testing::MakeBatch(1, 10));
  const size_t frame = record.ByteSizeLong() + recording_format::kFrameHeaderBytes;
  for (int i = 0; i < 200; ++i) {
    ASSERT_TRUE((*writer)->Append(record).ok());
    // In memory: less than flush_bytes plus the frame that crossed it.
    const uint64_t on_disk = std::filesystem::file_size(partial);
    EXPECT_LT((*writer)->bytes() - on_disk, options.flush_bytes + frame) << "after record " << i;
  }
  EXPECT_GT(std::filesystem::file_size(partial), 100 * frame);
  ASSERT_TRUE((*writer)->Close().ok());
}

TEST_F(RecordingWriterTest, BufferIsWrittenOutAfterTheFlushInterval) {
  const auto path = dir_ / "interval.rqfrec";
  RecordingWriterOptions options;
  options.flush_interval = std::chrono::milliseconds(20);
  auto writer = RecordingWriter::Open(path, testing::MakeHeader("run-e"), options);
  ASSERT_TRUE(writer.ok());
  const uint64_t header_bytes = std::filesystem::file_size((*writer)->partial_path());
  recording::Record record;
  *record.mutable_episode() = ToRecording(testing::MakeEpisode(1));
  ASSERT_TRUE((*writer)->Append(record).ok());
  EXPECT_EQ(std::filesystem::file_size((*writer)->partial_path()), header_bytes);
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  ASSERT_TRUE((*writer)->MaybeFlush().ok());
  EXPECT_EQ(std::filesystem::file_size((*writer)->partial_path()), (*writer)->bytes());
}

TEST_F(RecordingWriterTest, OpenRefusesToReplaceAnExistingRecordingUnlessAskedTo) {
  const auto path = dir_ / "exists.rqfrec";
  testing::WriteBytes(path, "old");
  auto refused = RecordingWriter::Open(path, testing::MakeHeader("run-f"));
  ASSERT_FALSE(refused.ok());
  EXPECT_EQ(refused.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(refused.status().message().find(path.string()), std::string::npos);

  RecordingWriterOptions options;
  options.overwrite = true;
  auto writer = RecordingWriter::Open(path, testing::MakeHeader("run-f"), options);
  ASSERT_TRUE(writer.ok()) << writer.status().ToString();
  ASSERT_TRUE((*writer)->Close().ok());
  auto reader = RecordingReader::Open(path);
  ASSERT_TRUE(reader.ok());
  EXPECT_EQ((*reader)->header().run_id(), "run-f");
}

TEST_F(RecordingWriterTest, RecordWithoutPayloadIsRefused) {
  auto writer = RecordingWriter::Open(dir_ / "empty.rqfrec", testing::MakeHeader("run-g"));
  ASSERT_TRUE(writer.ok());
  recording::Record record;
  record.set_receive_time_ns(5);
  EXPECT_EQ((*writer)->Append(record).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ((*writer)->records(), 0);
}

TEST_F(RecordingWriterTest, InvalidOptionsAndUnwritablePathsAreErrors) {
  RecordingWriterOptions options;
  options.flush_bytes = 0;
  EXPECT_EQ(RecordingWriter::Open(dir_ / "x.rqfrec", testing::MakeHeader("r"), options).status().code(),
            StatusCode::kInvalidArgument);
  EXPECT_EQ(
      RecordingWriter::Open(dir_ / "no" / "such" / "dir.rqfrec", testing::MakeHeader("r")).status().code(),
      StatusCode::kIoError);
}

TEST_F(RecordingWriterTest, AppendAfterCloseIsRefused) {
  auto writer = RecordingWriter::Open(dir_ / "closed.rqfrec", testing::MakeHeader("run-h"));
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->Close().ok());
  EXPECT_FALSE((*writer)->Append(testing::SmallRecords()[0]).ok());
  EXPECT_FALSE((*writer)->Close().ok());
}

}  // namespace
}  // namespace rqf
