// Includes the generated wire type rqf::ProcessHeartbeat (see heartbeat.h), so that the headers of the learner
// and the actor need not.
#include "common/transport/heartbeat.h"

#include <unistd.h>

#include "common/transport/reader.h"
#include "common/transport/writer.h"
#include "idl/status.h"

namespace rqf {

static_assert(uint8_t(ProcessKind::kLearner) == kProcessLearner);
static_assert(uint8_t(ProcessKind::kTrainActor) == kProcessTrainActor);
static_assert(uint8_t(ProcessKind::kEvalActor) == kProcessEvalActor);
static_assert(uint8_t(ProcessKind::kLauncher) == kProcessLauncher);
static_assert(uint8_t(ProcessKind::kRecorder) == kProcessRecorder);
static_assert(uint8_t(ProcessState::kStarting) == kStateStarting);
static_assert(uint8_t(ProcessState::kWaitingForWeights) == kStateWaitingForWeights);
static_assert(uint8_t(ProcessState::kRunning) == kStateRunning);
static_assert(uint8_t(ProcessState::kThrottled) == kStateThrottled);
static_assert(uint8_t(ProcessState::kStopping) == kStateStopping);
static_assert(uint8_t(ProcessState::kPaused) == kStatePaused);

struct HeartbeatWriter::Impl {
  std::unique_ptr<transport::Writer<ProcessHeartbeat>> writer;
};
struct HeartbeatReader::Impl {
  std::unique_ptr<transport::Reader<ProcessHeartbeat>> reader;
  std::vector<ProcessHeartbeat> samples;
};

HeartbeatWriter::HeartbeatWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HeartbeatWriter::~HeartbeatWriter() = default;

transport::TransportStatus HeartbeatWriter::Create(const transport::Participant& participant,
                                                   std::unique_ptr<HeartbeatWriter>* writer) {
  auto impl = std::make_unique<Impl>();
  transport::TransportStatus status = transport::Writer<ProcessHeartbeat>::Create(participant, &impl->writer);
  if (!status.ok()) return status;
  writer->reset(new HeartbeatWriter(std::move(impl)));
  return status;
}

transport::TransportStatus HeartbeatWriter::Write(const Heartbeat& heartbeat) {
  ProcessHeartbeat sample;
  sample.run_id(heartbeat.run_id);
  sample.process_kind(heartbeat.process_kind);
  sample.id(heartbeat.id);
  sample.host(heartbeat.host);
  sample.pid(heartbeat.pid);
  sample.state(heartbeat.state);
  sample.env_steps_per_s(heartbeat.env_steps_per_s);
  sample.updates_per_s(heartbeat.updates_per_s);
  sample.samples_per_s(heartbeat.samples_per_s);
  sample.last_version_seen(heartbeat.last_version_seen);
  sample.timestamp_ns(heartbeat.timestamp_ns);
  sample.env_steps_sent(heartbeat.env_steps_sent);
  return impl_->writer->Write(sample, std::chrono::milliseconds(0));
}

HeartbeatReader::HeartbeatReader(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
HeartbeatReader::~HeartbeatReader() = default;

transport::TransportStatus HeartbeatReader::Create(const transport::Participant& participant,
                                                   std::unique_ptr<HeartbeatReader>* reader) {
  auto impl = std::make_unique<Impl>();
  transport::TransportStatus status = transport::Reader<ProcessHeartbeat>::Create(participant, &impl->reader);
  if (!status.ok()) return status;
  reader->reset(new HeartbeatReader(std::move(impl)));
  return status;
}

transport::TransportStatus HeartbeatReader::Take(std::size_t max, std::chrono::nanoseconds timeout,
                                                 std::vector<Heartbeat>* heartbeats) {
  heartbeats->clear();
  transport::TransportStatus status = impl_->reader->Take(max, timeout, &impl_->samples);
  if (!status.ok()) return status;
  for (const ProcessHeartbeat& sample : impl_->samples) {
    Heartbeat& h = heartbeats->emplace_back();
    h.run_id = sample.run_id();
    h.process_kind = sample.process_kind();
    h.id = sample.id();
    h.host = sample.host();
    h.pid = sample.pid();
    h.state = sample.state();
    h.env_steps_per_s = sample.env_steps_per_s();
    h.updates_per_s = sample.updates_per_s();
    h.samples_per_s = sample.samples_per_s();
    h.last_version_seen = sample.last_version_seen();
    h.timestamp_ns = sample.timestamp_ns();
    h.env_steps_sent = sample.env_steps_sent();
  }
  return status;
}

std::string HostName() {
  char name[256] = {};
  if (gethostname(name, sizeof(name) - 1) != 0) return "";
  return name;
}

int64_t RealtimeNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace rqf
