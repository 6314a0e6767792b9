// The publishing half of the two-process transport tests (dds_two_process_test spawns it).
//
//   rqf_dds_test_publisher --domain D --prefix P --mode params|transitions --count N [options]
//
// Prints "READY" once its writer matched the parent's reader, "RESULT key=value ..." at the end,
// and exits 0 iff every sample was written and acknowledged.
#include <sys/prctl.h>
#include <sys/resource.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <memory>
#include <string>
#include <thread>

#include <spdlog/sinks/stdout_sinks.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include "common/transport/participant.h"
#include "common/transport/writer.h"
#include "tests/common/transport/transport_test_support.h"

namespace {

using rqf::transport::Participant;
using rqf::transport::ParticipantOptions;
using rqf::transport::TransportStatus;
using rqf::transport::Writer;
using Clock = std::chrono::steady_clock;

struct Flags {
  int domain = 0;
  std::string prefix;
  std::string profile = "local";
  std::string discovery_server;
  std::string mode;
  uint64_t count = 0;
  uint32_t agents = 4;        // params
  int interval_ms = 50;       // params: pause between publishes
  uint32_t steps = 32;        // transitions: env steps per batch
  int write_timeout_ms = 50;  // transitions: per Write() call, retried until the overall deadline
  int deadline_s = 60;
  int heartbeat_ms = 0;      // 0: the topic's default
  bool no_ack_wait = false;  // params: publish without waiting for acknowledgements
};

int Fail(const std::string& what, const TransportStatus& status) {
  spdlog::error("publisher: {}: {}", what, status.ToString());
  std::printf("RESULT ok=0 error=%s\n", what.c_str());
  std::fflush(stdout);
  return 1;
}

int PublishParams(const Participant& participant, const Flags& flags) {
  std::unique_ptr<Writer<rqf::Params>> writer;
  TransportStatus status = Writer<rqf::Params>::Create(participant, &writer);
  if (!status.ok()) return Fail("create params writer", status);
  status = writer->WaitForMatchedReaders(1, std::chrono::seconds(20));
  if (!status.ok()) return Fail("wait for params reader", status);
  std::printf("READY\n");
  std::fflush(stdout);
  rqf::Params params = rqf::transport::testing::MakeParams(/*version=*/1, flags.agents);
  const Clock::time_point start = Clock::now();
  for (uint64_t version = 1; version <= flags.count; ++version) {
    params.version(version);
    params.update_count(version * 50);
    params.agents()[0].values()[0] = static_cast<float>(version);  // content changes with the version
    status = writer->Write(params, std::chrono::seconds(5));
    if (!status.ok()) return Fail("write params " + std::to_string(version), status);
    // One sample in flight at a time: the latency measured is a publish's, not a queue's.
    if (!flags.no_ack_wait) {
      status = writer->WaitForAcknowledgments(std::chrono::seconds(10));
      if (!status.ok()) return Fail("acknowledgement of params " + std::to_string(version), status);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(flags.interval_ms));
  }
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("RESULT ok=1 written=%llu elapsed_s=%.3f\n", static_cast<unsigned long long>(flags.count),
              elapsed);
  std::fflush(stdout);
  return 0;
}

int PublishTransitions(const Participant& participant, const Flags& flags) {
  rqf::transport::TopicQos qos = rqf::transport::DefaultQos<rqf::TransitionBatch>();
  if (flags.heartbeat_ms > 0) qos.heartbeat_period = std::chrono::milliseconds(flags.heartbeat_ms);
  std::unique_ptr<Writer<rqf::TransitionBatch>> writer;
  TransportStatus status = Writer<rqf::TransitionBatch>::Create(participant, qos, &writer);
  if (!status.ok()) return Fail("create transitions writer", status);
  status = writer->WaitForMatchedReaders(1, std::chrono::seconds(20));
  if (!status.ok()) return Fail("wait for transitions reader", status);
  std::printf("READY\n");
  std::fflush(stdout);
  const Clock::time_point start = Clock::now();
  const Clock::time_point deadline = start + std::chrono::seconds(flags.deadline_s);
  uint64_t timeouts = 0;
  rqf::TransitionBatch batch = rqf::transport::testing::MakeTransitionBatch(0, flags.steps, /*seed=*/1);
  for (uint64_t sequence = 0; sequence < flags.count; ++sequence) {
    batch.sequence_number(sequence);
    batch.team_reward()[0] = static_cast<float>(sequence);  // content changes with the number
    while (true) {
      status = writer->Write(batch, std::chrono::milliseconds(flags.write_timeout_ms));
      if (status.ok()) break;
      if (!status.IsTimeout()) return Fail("write transitions " + std::to_string(sequence), status);
      ++timeouts;  // back-pressure: the reader is behind; the same sample is tried again
      if (Clock::now() > deadline)
        return Fail("deadline passed at transitions " + std::to_string(sequence), status);
    }
  }
  const double write_s = std::chrono::duration<double>(Clock::now() - start).count();
  status = writer->WaitForAcknowledgments(std::chrono::seconds(30));
  if (!status.ok()) return Fail("final acknowledgement of transitions", status);
  const double elapsed = std::chrono::duration<double>(Clock::now() - start).count();
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  const double cpu_s = static_cast<double>(usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) +
                       static_cast<double>(usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) / 1e6;
  std::printf("RESULT ok=1 written=%llu write_timeouts=%llu write_s=%.3f elapsed_s=%.3f cpu_s=%.3f\n",
              static_cast<unsigned long long>(flags.count), static_cast<unsigned long long>(timeouts),
              write_s, elapsed, cpu_s);
  std::fflush(stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Die with the test that started us, whatever happens to it.
  prctl(PR_SET_PDEATHSIG, SIGKILL);
  spdlog::set_default_logger(spdlog::stderr_logger_mt("publisher"));

  Flags flags;
  CLI::App app("Publishing half of the rqf two-process transport tests");
  app.add_option("--domain", flags.domain)->required();
  app.add_option("--prefix", flags.prefix)->required();
  app.add_option("--profile", flags.profile);
  app.add_option("--discovery-server", flags.discovery_server);
  app.add_option("--mode", flags.mode)->required()->check(CLI::IsMember({"params", "transitions"}));
  app.add_option("--count", flags.count)->required()->check(CLI::PositiveNumber);
  app.add_option("--agents", flags.agents)->check(CLI::PositiveNumber);
  app.add_option("--interval-ms", flags.interval_ms)->check(CLI::NonNegativeNumber);
  app.add_option("--steps", flags.steps)->check(CLI::PositiveNumber);
  app.add_option("--write-timeout-ms", flags.write_timeout_ms)->check(CLI::NonNegativeNumber);
  app.add_option("--deadline-s", flags.deadline_s)->check(CLI::PositiveNumber);
  app.add_flag("--no-ack-wait", flags.no_ack_wait,
               "params: do not wait for acknowledgements between publishes");
  app.add_option("--heartbeat-ms", flags.heartbeat_ms, "transitions: writer heartbeat period (0: default)")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);

  ParticipantOptions options;
  options.domain_id = flags.domain;
  options.topic_prefix = flags.prefix;
  options.profile = flags.profile;
  options.discovery_server = flags.discovery_server;
  options.name = "rqf-test-publisher";
  std::unique_ptr<Participant> participant;
  TransportStatus status = Participant::Create(options, &participant);
  if (!status.ok()) return Fail("create participant", status);
  return flags.mode == "params" ? PublishParams(*participant, flags)
                                : PublishTransitions(*participant, flags);
}
