// Real DDS between two processes on this machine: this test subscribes, the child executable
// rqf_dds_test_publisher publishes (over shared memory with the "local" profile). Each test has its
// own topic prefix; the domain id comes from this process's id.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>

#include "common/transport/participant.h"
#include "common/transport/reader.h"
#include "tests/common/transport/transport_test_support.h"
#include "tests/integration/child_process.h"

#ifndef RQF_DDS_TEST_PUBLISHER
#error "RQF_DDS_TEST_PUBLISHER must name the publisher executable"
#endif

namespace rqf::transport {
namespace {

using std::chrono::milliseconds;
using std::chrono::seconds;
using Clock = std::chrono::steady_clock;

int64_t NowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

// Sorted-copy quantile, q in [0, 1].
double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0.0;
  std::sort(values.begin(), values.end());
  const size_t index =
      std::min(values.size() - 1, static_cast<size_t>(q * static_cast<double>(values.size() - 1) + 0.5));
  return values[index];
}

void ReportLatency(const std::string& what, const std::vector<double>& latencies_ms) {
  const double p50 = Quantile(latencies_ms, 0.5), p99 = Quantile(latencies_ms, 0.99),
               max = Quantile(latencies_ms, 1.0);
  std::printf(
      "[ MEASURED ] %s publish->take latency over %zu samples: median %.3f ms, p99 %.3f ms, max %.3f ms\n",
      what.c_str(), latencies_ms.size(), p50, p99, max);
  ::testing::Test::RecordProperty(what + "_latency_ms_p50", std::to_string(p50));
  ::testing::Test::RecordProperty(what + "_latency_ms_p99", std::to_string(p99));
}

class TwoProcessTransportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    options_ = testing::TestParticipantOptions(
        ::testing::UnitTest::GetInstance()->current_test_info()->name(), "rqf-test-subscriber");
    ASSERT_TRUE(Participant::Create(options_, &participant_).ok());
  }
  void TearDown() override {
    participant_.reset();
    // A killed child leaves its segments in /dev/shm.
    testing::CleanSharedMemory();
  }

  std::vector<std::string> PublisherArgs(const std::string& mode, uint64_t count) const {
    return {RQF_DDS_TEST_PUBLISHER,
            "--domain",
            std::to_string(options_.domain_id),
            "--prefix",
            options_.topic_prefix,
            "--mode",
            mode,
            "--count",
            std::to_string(count)};
  }

  ParticipantOptions options_;
  std::unique_ptr<Participant> participant_;
};

TEST_F(TwoProcessTransportTest, PaperSizedParamsReachTheOtherProcessIntact) {
  constexpr uint64_t kCount = 100;
  std::unique_ptr<Reader<Params>> reader;
  ASSERT_TRUE(Reader<Params>::Create(*participant_, &reader).ok());
  std::vector<std::string> args = PublisherArgs("params", kCount);
  args.insert(args.end(), {"--agents", "4", "--interval-ms", "20"});
  testing::ChildProcess publisher(args);
  ASSERT_TRUE(publisher.running());
  ASSERT_EQ(publisher.WaitForLine("READY", milliseconds(30000)), "READY");

  Params expected = testing::MakeParams(/*version=*/1, /*num_agents=*/4);
  const size_t bytes = 4 * expected.agents().size() * expected.agents()[0].values().size();
  std::vector<double> latencies_ms;
  std::vector<uint64_t> versions;
  std::vector<Params> taken;
  std::vector<SampleMeta> metas;
  const Clock::time_point deadline = Clock::now() + seconds(90);
  while ((versions.empty() || versions.back() < kCount) && Clock::now() < deadline) {
    if (!reader->Take(1, seconds(1), &taken, &metas).ok()) continue;
    latencies_ms.push_back(static_cast<double>(NowNs() - metas[0].source_timestamp_ns) / 1e6);
    const uint64_t version = taken[0].version();
    versions.push_back(version);
    expected.version(version);
    expected.update_count(version * 50);
    expected.agents()[0].values()[0] = static_cast<float>(version);
    EXPECT_TRUE(taken[0] == expected) << "params version " << version << " differs from what was sent";
  }
  const std::string result = publisher.WaitForLine("RESULT", milliseconds(30000));
  EXPECT_EQ(publisher.Wait(milliseconds(30000)), 0) << publisher.output();
  EXPECT_NE(result.find("ok=1"), std::string::npos) << result;

  ASSERT_FALSE(versions.empty());
  EXPECT_EQ(versions.back(), kCount);
  EXPECT_TRUE(std::is_sorted(versions.begin(), versions.end()));
  // KEEP_LAST 1 may skip a version if this side is slow to take; with one publish in flight at a
  // time nearly all arrive.
  EXPECT_GE(versions.size(), kCount * 9 / 10);
  std::printf("[ MEASURED ] %zu of %llu Params samples of %zu bytes received\n", versions.size(),
              static_cast<unsigned long long>(kCount), bytes);
  ReportLatency("params", latencies_ms);
}

// The learner's publishing pattern: write Params, wait for the acknowledgement, write the next, as
// fast as that allows. A reader busy 50 ms per sample (acting) must still get fresh weights steadily
// and end with the newest, not starve.
TEST_F(TwoProcessTransportTest, SlowParamsReaderStaysCurrentWhenTheWriterWaitsForAcknowledgments) {
  constexpr uint64_t kCount = 300;
  std::unique_ptr<Reader<Params>> reader;
  ASSERT_TRUE(Reader<Params>::Create(*participant_, &reader).ok());
  std::vector<std::string> args = PublisherArgs("params", kCount);
  args.insert(args.end(), {"--agents", "4", "--interval-ms", "0"});
  testing::ChildProcess publisher(args);
  ASSERT_TRUE(publisher.running());
  ASSERT_EQ(publisher.WaitForLine("READY", milliseconds(30000)), "READY");

  uint64_t received = 0, last = 0;
  std::vector<Params> taken;
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = start + seconds(60);
  while (last < kCount && Clock::now() < deadline) {
    if (!reader->Take(1, seconds(1), &taken).ok()) continue;
    ASSERT_GT(taken[0].version(), last) << "an older version after a newer one";
    last = taken[0].version();
    ++received;
    std::this_thread::sleep_for(milliseconds(50));  // the actor's work between weight updates
  }
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
  const std::string result = publisher.WaitForLine("RESULT", milliseconds(30000));
  EXPECT_EQ(publisher.Wait(milliseconds(30000)), 0) << publisher.output();
  EXPECT_EQ(last, kCount) << "the newest weights never arrived";
  // At most one per 50 ms can be taken; starvation (FACTS.md section 5) gives ~0.5-2 per second.
  EXPECT_GE(static_cast<double>(received) / elapsed_s, 5.0) << received << " in " << elapsed_s << " s";
  std::printf(
      "[ MEASURED ] slow params reader: %llu of %llu versions taken in %.2f s (%.1f/s), newest %llu; "
      "publisher: %s\n",
      static_cast<unsigned long long>(received), static_cast<unsigned long long>(kCount), elapsed_s,
      static_cast<double>(received) / elapsed_s, static_cast<unsigned long long>(last), result.c_str());
}

// Streams `count` batches of `steps` env steps from the child and checks that each arrives exactly
// once, in order, intact. With `pause_reader` this side stops taking for a second after the first
// batch, so both histories fill and the publisher must block (and retry), not drop.
void ExpectTransitionStreamIsLossless(const Participant& participant, std::vector<std::string> args,
                                      uint64_t count, uint32_t steps, bool pause_reader,
                                      const std::string& label) {
  std::unique_ptr<Reader<TransitionBatch>> reader;
  ASSERT_TRUE(Reader<TransitionBatch>::Create(participant, &reader).ok());
  args.insert(args.end(), {"--steps", std::to_string(steps), "--write-timeout-ms", "50"});
  testing::ChildProcess publisher(args);
  ASSERT_TRUE(publisher.running());
  ASSERT_EQ(publisher.WaitForLine("READY", milliseconds(30000)), "READY");

  const TransitionBatch reference = testing::MakeTransitionBatch(0, steps, /*seed=*/1);
  uint64_t next = 0;
  bool paused = false;
  std::vector<double> latencies_ms;
  std::vector<TransitionBatch> taken;
  std::vector<SampleMeta> metas;
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = start + seconds(120);
  while (next < count && Clock::now() < deadline) {
    if (!reader->Take(64, milliseconds(500), &taken, &metas).ok()) continue;
    const int64_t now = NowNs();
    for (size_t k = 0; k < taken.size(); ++k) {
      const TransitionBatch& batch = taken[k];
      ASSERT_EQ(batch.sequence_number(), next) << "lost, repeated or reordered batch";
      ASSERT_EQ(batch.team_reward()[0], static_cast<float>(next));
      ASSERT_EQ(batch.obs(), reference.obs());
      ASSERT_EQ(batch.next_obs().size(), reference.next_obs().size());
      latencies_ms.push_back(static_cast<double>(now - metas[k].source_timestamp_ns) / 1e6);
      ++next;
    }
    if (pause_reader && !paused) {
      paused = true;
      std::this_thread::sleep_for(seconds(1));
    }
  }
  const double elapsed_s = std::chrono::duration<double>(Clock::now() - start).count();
  const std::string result = publisher.WaitForLine("RESULT", milliseconds(60000));
  EXPECT_EQ(publisher.Wait(milliseconds(30000)), 0) << publisher.output();
  ASSERT_NE(result.find("ok=1"), std::string::npos) << result;
  EXPECT_EQ(next, count);
  EXPECT_EQ(reader->SamplesLost(), 0);
  EXPECT_TRUE(reader->Take(1, milliseconds(200), &taken).IsTimeout()) << "more batches than were sent";
  if (pause_reader) {
    EXPECT_EQ(result.find("write_timeouts=0 "), std::string::npos)
        << "the paused reader never blocked the writer: " << result;
  }
  const size_t batch_bytes =
      4 * (reference.obs().size() * 2 + reference.actions().size() + steps) + 2 * steps;
  std::printf(
      "[ MEASURED ] %s: %llu TransitionBatch samples of ~%zu bytes, none lost, in %.2f s (%.0f batches/s)%s; "
      "publisher: %s\n",
      label.c_str(), static_cast<unsigned long long>(next), batch_bytes, elapsed_s,
      static_cast<double>(next) / elapsed_s, pause_reader ? " incl. a 1 s pause" : "", result.c_str());
  ReportLatency(label, latencies_ms);
}

TEST_F(TwoProcessTransportTest, TransitionBatchesArriveOnceAndInOrderDespiteAPausedReader) {
  ExpectTransitionStreamIsLossless(*participant_, PublisherArgs("transitions", 5000), /*count=*/5000,
                                   /*steps=*/32,
                                   /*pause_reader=*/true, "transitions_paused_reader");
}

TEST_F(TwoProcessTransportTest, TransitionBatchesAtFullSpeedLoseNothing) {
  // Latency here includes queueing: the publisher writes as fast as the reader lets it.
  ExpectTransitionStreamIsLossless(*participant_, PublisherArgs("transitions", 20000), /*count=*/20000,
                                   /*steps=*/32, /*pause_reader=*/false, "transitions_full_speed");
}

// The multi-host profile on one machine: UDP only (1472-byte messages), discovery through a real
// Fast DDS discovery server process, no multicast and no shared memory.
TEST(TwoProcessMultihostTest, ParamsAndTransitionsCrossUdpThroughADiscoveryServer) {
  const int port = 21000 + static_cast<int>(getpid() % 20000);
  const std::string server_address = "127.0.0.1:" + std::to_string(port);
  testing::ChildProcess server(
      {"/usr/bin/fast-discovery-server", "-i", "0", "-l", "127.0.0.1", "-p", std::to_string(port)});
  ASSERT_TRUE(server.running());

  ParticipantOptions options = testing::TestParticipantOptions("multihost", "rqf-test-subscriber");
  options.profile = "multihost";
  options.discovery_server = server_address;
  std::unique_ptr<Participant> participant;
  ASSERT_TRUE(Participant::Create(options, &participant).ok());
  std::vector<std::string> base = {RQF_DDS_TEST_PUBLISHER,
                                   "--domain",
                                   std::to_string(options.domain_id),
                                   "--prefix",
                                   options.topic_prefix,
                                   "--profile",
                                   "multihost",
                                   "--discovery-server",
                                   server_address};

  {
    constexpr uint64_t kCount = 20;
    std::unique_ptr<Reader<Params>> reader;
    ASSERT_TRUE(Reader<Params>::Create(*participant, &reader).ok());
    std::vector<std::string> args = base;
    args.insert(args.end(), {"--mode", "params", "--count", std::to_string(kCount), "--interval-ms", "20"});
    testing::ChildProcess publisher(args);
    ASSERT_EQ(publisher.WaitForLine("READY", milliseconds(30000)), "READY");
    std::vector<double> latencies_ms;
    uint64_t last = 0;
    std::vector<Params> taken;
    std::vector<SampleMeta> metas;
    const Clock::time_point deadline = Clock::now() + seconds(60);
    while (last < kCount && Clock::now() < deadline) {
      if (!reader->Take(1, seconds(1), &taken, &metas).ok()) continue;
      latencies_ms.push_back(static_cast<double>(NowNs() - metas[0].source_timestamp_ns) / 1e6);
      last = taken[0].version();
      EXPECT_EQ(taken[0].agents().size(), 4u);
      EXPECT_EQ(taken[0].agents()[0].values()[0], static_cast<float>(last));
    }
    EXPECT_EQ(last, kCount);
    EXPECT_EQ(publisher.Wait(milliseconds(30000)), 0) << publisher.output();
    ReportLatency("multihost_params", latencies_ms);
  }
  std::vector<std::string> args = base;
  args.insert(args.end(), {"--mode", "transitions", "--count", "2000"});
  ExpectTransitionStreamIsLossless(*participant, args, /*count=*/2000, /*steps=*/32, /*pause_reader=*/false,
                                   "multihost_transitions");
  participant.reset();
  EXPECT_EQ(server.Wait(milliseconds(10)), -1);  // still running until killed: it did not crash
  testing::CleanSharedMemory();
}

}  // namespace
}  // namespace rqf::transport
