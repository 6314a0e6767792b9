// Heartbeats on rqf/status, behind a header that does not name the wire type.
//
// Why a wrapper: it keeps the generated wire type (rqf::ProcessHeartbeat from idl/status.idl) and its
// Fast DDS support out of the learner's and the actor's headers; heartbeat.cc is the one file that includes it.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/transport/participant.h"
#include "common/transport/transport_status.h"

namespace rqf {

// The values of idl/status.idl's kProcess* and kState* (checked in heartbeat.cc).
enum class ProcessKind : uint8_t {
  kLearner = 0,
  kTrainActor = 1,
  kEvalActor = 2,
  kLauncher = 3,
  kRecorder = 4
};
enum class ProcessState : uint8_t {
  kStarting = 0,
  kWaitingForWeights = 1,
  kRunning = 2,
  kThrottled = 3,
  kStopping = 4,
  kPaused = 5  // the learner holds the run (an operator's pause)
};

// One rqf::ProcessHeartbeat sample, field for field.
struct Heartbeat {
  std::string run_id;
  uint8_t process_kind = 0;  // ProcessKind, as sent (a reader may see unknown values)
  uint32_t id = 0;           // actor id; 0 for the learner
  std::string host;
  int32_t pid = 0;
  uint8_t state = 0;  // ProcessState, as sent
  double env_steps_per_s = 0;
  double updates_per_s = 0;
  double samples_per_s = 0;
  uint64_t last_version_seen = 0;
  int64_t timestamp_ns = 0;  // CLOCK_REALTIME, nanoseconds since the Unix epoch
  uint64_t env_steps_sent = 0;  // train actors: env steps sent, by the actor's count of the insert credit
};

class HeartbeatWriter {
 public:
  static transport::TransportStatus Create(const transport::Participant& participant,
                                           std::unique_ptr<HeartbeatWriter>* writer);
  ~HeartbeatWriter();
  // Best effort: never blocks.
  transport::TransportStatus Write(const Heartbeat& heartbeat);

 private:
  struct Impl;
  explicit HeartbeatWriter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

class HeartbeatReader {
 public:
  static transport::TransportStatus Create(const transport::Participant& participant,
                                           std::unique_ptr<HeartbeatReader>* reader);
  ~HeartbeatReader();
  // Like transport::Reader::Take: waits up to `timeout` for one heartbeat, then takes up to `max`.
  transport::TransportStatus Take(std::size_t max, std::chrono::nanoseconds timeout,
                                  std::vector<Heartbeat>* heartbeats);

 private:
  struct Impl;
  explicit HeartbeatReader(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// The host name of this machine ("" if unknown), for Heartbeat::host.
std::string HostName();
// CLOCK_REALTIME now in nanoseconds since the Unix epoch.
int64_t RealtimeNowNs();

}  // namespace rqf
