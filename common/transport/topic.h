#pragma once

#include <chrono>
#include <cstdint>
#include <string>
#include <string_view>

#include "common/transport/transport_status.h"
#include "common/transport/wire_types.h"

namespace rqf::transport {

enum class Reliability { kBestEffort, kReliable };
enum class Durability {
  kVolatile,        // a reader sees only what is written after it matched
  kTransientLocal,  // a late-joining reader gets what the writer still holds (its last `depth`)
};
enum class History {
  kKeepLast,  // keep the newest `depth` samples; older ones are replaced (never blocks)
  kKeepAll,   // keep everything up to max_samples; a full history makes Write() block
};

// The quality of service of one topic, on both its writers and its readers. The defaults per topic
// are the contract the learner and actors are built on (see DefaultQos); the XML profiles in
// deploy/profiles only choose the transports and discovery.
struct TopicQos {
  Reliability reliability = Reliability::kReliable;
  Durability durability = Durability::kVolatile;
  History history = History::kKeepAll;
  // kKeepLast: samples kept per endpoint. Ignored for kKeepAll. Default 1.
  int32_t depth = 1;
  // kKeepAll: the most samples a writer holds that are not yet acknowledged by every reader; when
  // reached, Write() blocks until a reader acknowledges one (back-pressure) or its timeout passes.
  // Larger = more in flight (throughput), more memory. Default 64.
  int32_t writer_max_samples = 64;
  // kKeepAll: the most samples a reader holds that the application has not taken; when reached, the
  // reader stops acknowledging, which fills the writer and blocks it. Default 256.
  int32_t reader_max_samples = 256;
  // true: write() hands the sample to a Fast DDS thread that sends it, so a large sample to many
  // readers does not hold up the writing thread. false: write() sends before returning.
  bool asynchronous_publish = false;
  // How often a reliable writer announces what it has, which is what prompts readers to acknowledge
  // and to ask for repairs (after a reader had no room, or over a lossy link). Default 20 ms: Fast
  // DDS's 3 s default would stall a back-pressured stream for seconds after every full history.
  std::chrono::milliseconds heartbeat_period{20};

  // Ok iff the fields are consistent (positive sizes, a reliable topic for kKeepAll, ...).
  TransportStatus Validate() const;
};

// The QoS each topic is designed for:
//   transitions  RELIABLE VOLATILE KEEP_ALL, bounded (writer 64 / reader 256 batches): back-pressure;
//   episodes     RELIABLE VOLATILE KEEP_ALL, bounded (writer 256 / reader 1024);
//   params       RELIABLE TRANSIENT_LOCAL KEEP_LAST 1, asynchronous publish (2.2 MB samples);
//   control      RELIABLE TRANSIENT_LOCAL KEEP_LAST 1;
//   status       BEST_EFFORT VOLATILE KEEP_LAST 64 (heartbeats of many processes on one topic);
//   command      RELIABLE VOLATILE KEEP_LAST 32 (volatile: a learner that starts later never sees an old command);
//   command_reply RELIABLE VOLATILE KEEP_LAST 32.
TopicQos DefaultQos(Topic topic);

template <typename T>
TopicQos DefaultQos() {
  return DefaultQos(TopicOf<T>::kTopic);
}

// Where a sample came from and when, as the reader saw it.
struct SampleMeta {
  // When the writer called Write(), CLOCK_REALTIME nanoseconds since the Unix epoch (the writer's
  // clock: only comparable with the reader's clock on one host or with synchronised clocks).
  int64_t source_timestamp_ns = 0;
  // Identifies the writer (its DDS GUID): samples of one writer carry the same id.
  std::string writer_id;
};

}  // namespace rqf::transport
