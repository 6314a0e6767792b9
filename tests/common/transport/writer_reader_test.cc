// Writer<T> and Reader<T> between two participants of one process: round trips of every wire type
// and the QoS contracts the learner and actors rely on.
#include <chrono>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "common/transport/participant.h"
#include "common/transport/reader.h"
#include "common/transport/writer.h"
#include "tests/common/transport/transport_test_support.h"

namespace rqf::transport {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;

constexpr seconds kMatchTimeout{10};
constexpr seconds kDataTimeout{10};

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Participants remove their own shared-memory files when destroyed; this removes what a crashed
// test left, once per binary ("fastdds shm clean" takes ~2 s).
class CleanSharedMemoryAtExit : public ::testing::Environment {
 public:
  void TearDown() override { testing::CleanSharedMemory(); }
};
[[maybe_unused]] const ::testing::Environment* const kCleanSharedMemory =
    ::testing::AddGlobalTestEnvironment(new CleanSharedMemoryAtExit);

class WriterReaderTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const ParticipantOptions options =
        testing::TestParticipantOptions(::testing::UnitTest::GetInstance()->current_test_info()->name());
    ParticipantOptions publisher_options = options, subscriber_options = options;
    publisher_options.name = "rqf-test-publisher";
    subscriber_options.name = "rqf-test-subscriber";
    ASSERT_TRUE(Participant::Create(publisher_options, &publisher_).ok());
    ASSERT_TRUE(Participant::Create(subscriber_options, &subscriber_).ok());
  }
  void TearDown() override {
    publisher_.reset();
    subscriber_.reset();
  }

  // Writes `sample` once a reader is matched and returns what the reader takes.
  template <typename T>
  void ExpectRoundTrip(const T& sample) {
    std::unique_ptr<Writer<T>> writer;
    std::unique_ptr<Reader<T>> reader;
    ASSERT_TRUE(Writer<T>::Create(*publisher_, &writer).ok());
    ASSERT_TRUE(Reader<T>::Create(*subscriber_, &reader).ok());
    // Both ends must have matched: a best-effort reader drops samples of a writer it does not know yet.
    ASSERT_TRUE(writer->WaitForMatchedReaders(1, kMatchTimeout).ok());
    ASSERT_TRUE(reader->WaitForMatchedWriters(1, kMatchTimeout).ok());
    const int64_t before = NowNs();
    TransportStatus status = writer->Write(sample, seconds(5));
    ASSERT_TRUE(status.ok()) << status.ToString();
    std::vector<T> taken;
    std::vector<SampleMeta> metas;
    status = reader->Take(/*max_samples=*/10, kDataTimeout, &taken, &metas);
    ASSERT_TRUE(status.ok()) << status.ToString();
    ASSERT_EQ(taken.size(), 1u);
    EXPECT_TRUE(taken[0] == sample);
    ASSERT_EQ(metas.size(), 1u);
    EXPECT_GE(metas[0].source_timestamp_ns, before - 1'000'000);  // the writer's clock, same host
    EXPECT_LE(metas[0].source_timestamp_ns, NowNs());
    EXPECT_EQ(metas[0].writer_id.size(), 32u);
  }

  std::unique_ptr<Participant> publisher_;
  std::unique_ptr<Participant> subscriber_;
};

TEST_F(WriterReaderTest, TransitionBatchRoundTripsEveryField) {
  ExpectRoundTrip(testing::MakeTransitionBatch(/*sequence_number=*/7, /*num_steps=*/32, /*seed=*/3));
}

TEST_F(WriterReaderTest, EpisodeReportRoundTripsEveryField) {
  ExpectRoundTrip(testing::MakeEpisodeReport(/*seed=*/5, /*length=*/100));
}

TEST_F(WriterReaderTest, ParamsOfThePapersSizeRoundTrip) {
  const Params params = testing::MakeParams(/*version=*/2, /*num_agents=*/4);
  ASSERT_EQ(params.agents()[0].values().size(), 144134u);  // far beyond fastddsgen's 100-element guess
  ExpectRoundTrip(params);
}

TEST_F(WriterReaderTest, ControlRoundTripsEveryField) { ExpectRoundTrip(testing::MakeControl(/*seed=*/9)); }

TEST_F(WriterReaderTest, HeartbeatRoundTripsEveryField) { ExpectRoundTrip(testing::MakeHeartbeat(/*seed=*/4)); }

TEST_F(WriterReaderTest, LateJoiningReaderGetsOnlyTheLastParams) {
  std::unique_ptr<Writer<Params>> writer;
  ASSERT_TRUE(Writer<Params>::Create(*publisher_, &writer).ok());
  for (uint64_t version = 1; version <= 3; ++version) {
    ASSERT_TRUE(writer->Write(testing::MakeParams(version, /*num_agents=*/4), seconds(5)).ok());
  }
  // The reader joins after all three were written.
  std::unique_ptr<Reader<Params>> reader;
  ASSERT_TRUE(Reader<Params>::Create(*subscriber_, &reader).ok());
  std::vector<Params> taken;
  ASSERT_TRUE(reader->Take(10, kDataTimeout, &taken).ok());
  ASSERT_EQ(taken.size(), 1u);
  EXPECT_EQ(taken[0].version(), 3u);
  EXPECT_EQ(testing::ParamsChecksum(taken[0]), testing::ParamsChecksum(testing::MakeParams(3, 4)));
  // Nothing older follows.
  EXPECT_TRUE(reader->Take(10, milliseconds(300), &taken).IsTimeout());
}

TEST_F(WriterReaderTest, LateJoiningReaderGetsTheLastControl) {
  std::unique_ptr<Writer<Control>> writer;
  ASSERT_TRUE(Writer<Control>::Create(*publisher_, &writer).ok());
  ASSERT_TRUE(writer->Write(testing::MakeControl(1), seconds(5)).ok());
  ASSERT_TRUE(writer->Write(testing::MakeControl(2), seconds(5)).ok());
  std::unique_ptr<Reader<Control>> reader;
  ASSERT_TRUE(Reader<Control>::Create(*subscriber_, &reader).ok());
  std::vector<Control> taken;
  ASSERT_TRUE(reader->Take(10, kDataTimeout, &taken).ok());
  ASSERT_EQ(taken.size(), 1u);
  EXPECT_TRUE(taken[0] == testing::MakeControl(2));
}

TEST_F(WriterReaderTest, TakeTimesOutWhenNothingIsWritten) {
  std::unique_ptr<Reader<EpisodeReport>> reader;
  ASSERT_TRUE(Reader<EpisodeReport>::Create(*subscriber_, &reader).ok());
  std::vector<EpisodeReport> taken;
  const Clock::time_point start = Clock::now();
  TransportStatus status = reader->Take(1, milliseconds(200), &taken);
  const auto waited = Clock::now() - start;
  EXPECT_TRUE(status.IsTimeout()) << status.ToString();
  EXPECT_TRUE(taken.empty());
  EXPECT_GE(waited, milliseconds(190));
  EXPECT_LT(waited, seconds(2));
  EXPECT_TRUE(reader->WaitForData(milliseconds(50)).IsTimeout());
  EXPECT_EQ(reader->Take(0, milliseconds(1), &taken).code(), TransportCode::kInvalidArgument);
}

TEST_F(WriterReaderTest, MatchedCountsSeeBothEnds) {
  std::unique_ptr<Writer<EpisodeReport>> writer;
  std::unique_ptr<Reader<EpisodeReport>> reader_a, reader_b;
  ASSERT_TRUE(Writer<EpisodeReport>::Create(*publisher_, &writer).ok());
  EXPECT_EQ(writer->MatchedReaders(), 0);
  EXPECT_TRUE(writer->WaitForMatchedReaders(1, milliseconds(100)).IsTimeout());
  ASSERT_TRUE(Reader<EpisodeReport>::Create(*subscriber_, &reader_a).ok());
  ASSERT_TRUE(Reader<EpisodeReport>::Create(*subscriber_, &reader_b).ok());
  EXPECT_TRUE(writer->WaitForMatchedReaders(2, kMatchTimeout).ok());
  EXPECT_TRUE(reader_a->WaitForMatchedWriters(1, kMatchTimeout).ok());
  EXPECT_EQ(writer->MatchedReaders(), 2);
}

TEST_F(WriterReaderTest, OtherTopicPrefixInTheSameDomainIsNotSeen) {
  ParticipantOptions other = testing::TestParticipantOptions("other_run");
  std::unique_ptr<Participant> other_run;
  ASSERT_TRUE(Participant::Create(other, &other_run).ok());
  std::unique_ptr<Writer<Control>> writer;
  std::unique_ptr<Reader<Control>> reader;
  ASSERT_TRUE(Writer<Control>::Create(*other_run, &writer).ok());
  ASSERT_TRUE(Reader<Control>::Create(*subscriber_, &reader).ok());
  ASSERT_TRUE(writer->Write(testing::MakeControl(1), seconds(1)).ok());
  std::vector<Control> taken;
  EXPECT_TRUE(reader->Take(1, milliseconds(500), &taken).IsTimeout());
  EXPECT_EQ(reader->MatchedWriters(), 0);
}

TEST_F(WriterReaderTest, AcknowledgmentsArriveOnceTheReaderHasTheSamples) {
  std::unique_ptr<Writer<TransitionBatch>> writer;
  std::unique_ptr<Reader<TransitionBatch>> reader;
  ASSERT_TRUE(Writer<TransitionBatch>::Create(*publisher_, &writer).ok());
  ASSERT_TRUE(Reader<TransitionBatch>::Create(*subscriber_, &reader).ok());
  ASSERT_TRUE(writer->WaitForMatchedReaders(1, kMatchTimeout).ok());
  for (uint64_t k = 0; k < 10; ++k)
    ASSERT_TRUE(writer->Write(testing::MakeTransitionBatch(k, 8, 1), seconds(5)).ok());
  TransportStatus status = writer->WaitForAcknowledgments(seconds(10));
  ASSERT_TRUE(status.ok()) << status.ToString();
  // Acknowledged means in the reader's history: all ten can be taken without waiting for the network.
  std::vector<TransitionBatch> taken;
  ASSERT_TRUE(reader->Take(100, milliseconds(0), &taken).ok());
  EXPECT_EQ(taken.size(), 10u);
}

// Back-pressure: a reader that does not take fills its history and then the writer's; Write() then
// blocks and times out instead of dropping, and once the reader takes, every sample arrives in order.
TEST_F(WriterReaderTest, FullTransitionHistoryBlocksWritesAndLosesNothing) {
  TopicQos qos = DefaultQos<TransitionBatch>();
  qos.writer_max_samples = 4;
  qos.reader_max_samples = 4;
  std::unique_ptr<Writer<TransitionBatch>> writer;
  std::unique_ptr<Reader<TransitionBatch>> reader;
  ASSERT_TRUE(Writer<TransitionBatch>::Create(*publisher_, qos, &writer).ok());
  ASSERT_TRUE(Reader<TransitionBatch>::Create(*subscriber_, qos, &reader).ok());
  ASSERT_TRUE(writer->WaitForMatchedReaders(1, kMatchTimeout).ok());

  uint64_t written = 0;
  TransportStatus status;
  // At most reader + writer history (8) can be accepted before the writer must block; allow slack
  // for samples Fast DDS has in flight, but the loop is bounded either way. Blocked means a whole second
  // without room: a shorter wait can end on a loaded machine while the acknowledgement that frees a slot of
  // the writer's history is still on its way, and the next write finds room after all.
  while (written < 64) {
    status = writer->Write(testing::MakeTransitionBatch(written, 4, 2), milliseconds(1000));
    if (!status.ok()) break;
    ++written;
  }
  ASSERT_TRUE(status.IsTimeout()) << "wrote " << written
                                  << " samples without blocking: " << status.ToString();
  EXPECT_GE(written, 4u);
  EXPECT_LE(written, 12u);
  const Clock::time_point start = Clock::now();
  const bool still_blocked =
      writer->Write(testing::MakeTransitionBatch(written, 4, 2), milliseconds(150)).IsTimeout();
  EXPECT_TRUE(still_blocked);
  if (!still_blocked) ++written;  // it went out: the drain below must not write it again
  EXPECT_GE(Clock::now() - start, milliseconds(150));

  // Drain while writing the rest: every sequence number exactly once, in order.
  const uint64_t total = written + 40;
  std::vector<uint64_t> received;
  std::vector<TransitionBatch> taken;
  const Clock::time_point deadline = Clock::now() + seconds(30);
  while (received.size() < total && Clock::now() < deadline) {
    if (written < total && writer->Write(testing::MakeTransitionBatch(written, 4, 2), milliseconds(5)).ok()) {
      ++written;
    }
    if (reader->Take(2, milliseconds(5), &taken).ok()) {
      for (const TransitionBatch& batch : taken) {
        EXPECT_TRUE(batch == testing::MakeTransitionBatch(batch.sequence_number(), 4, 2));
        received.push_back(batch.sequence_number());
      }
    }
  }
  ASSERT_EQ(received.size(), total);
  for (uint64_t k = 0; k < total; ++k) ASSERT_EQ(received[k], k);
  EXPECT_EQ(reader->SamplesLost(), 0);
}

TEST_F(WriterReaderTest, KeepLastParamsWriterNeverBlocksWithoutReaders) {
  std::unique_ptr<Writer<Params>> writer;
  ASSERT_TRUE(Writer<Params>::Create(*publisher_, &writer).ok());
  const Params params = testing::MakeParams(1, 1);
  for (int k = 0; k < 20; ++k) ASSERT_TRUE(writer->Write(params, milliseconds(0)).ok());
}

}  // namespace
}  // namespace rqf::transport
