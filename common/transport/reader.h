#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/transport/participant.h"
#include "common/transport/topic.h"
#include "common/transport/transport_status.h"

namespace rqf::transport {

class ReaderCore;  // untyped, in reader.cc

// Receives samples of one wire type T from its topic (TopicOf<T>). Samples wait in the reader's
// history until taken; on a KEEP_ALL topic a full history (reader_max_samples not yet taken) makes
// the reader stop acknowledging, which in turn blocks the writers: taking is what lets them go on.
//
// The reader checks nothing about the content (run id, shapes, finiteness): that is the caller's.
//
// Thread safety: all methods may be called from any thread; concurrent Take() calls each get
// different samples.
template <typename T>
class Reader {
 public:
  // Creates a reader of `participant`'s topic for T with `qos` (see DefaultQos).
  static TransportStatus Create(const Participant& participant, const TopicQos& qos,
                                std::unique_ptr<Reader>* reader);
  static TransportStatus Create(const Participant& participant, std::unique_ptr<Reader>* reader) {
    return Create(participant, DefaultQos<T>(), reader);
  }

  ~Reader();
  Reader(const Reader&) = delete;
  Reader& operator=(const Reader&) = delete;

  // Waits up to `timeout` for at least one sample, then takes what is there, at most `max_samples`
  // (>= 1), oldest first, without waiting further. Replaces the contents of *samples (and of *metas,
  // if given, one entry per sample). Ok iff at least one sample was taken; kTimeout if none came.
  TransportStatus Take(std::size_t max_samples, std::chrono::nanoseconds timeout, std::vector<T>* samples,
                       std::vector<SampleMeta>* metas = nullptr);

  // Ok as soon as a sample is waiting to be taken; kTimeout if none arrives within `timeout`.
  TransportStatus WaitForData(std::chrono::nanoseconds timeout) const;

  // Writers currently matched (discovered, compatible QoS).
  int MatchedWriters() const;
  // Ok once at least `count` writers are matched; kTimeout if that does not happen within `timeout`.
  TransportStatus WaitForMatchedWriters(int count, std::chrono::nanoseconds timeout) const;

  // Samples DDS knows were lost on the way (gaps of a best-effort stream), since creation.
  int64_t SamplesLost() const;

  // The DDS topic name, e.g. "rqf/params".
  const std::string& topic_name() const;

 private:
  explicit Reader(std::unique_ptr<ReaderCore> core);
  std::unique_ptr<ReaderCore> core_;
};

#define RQF_EXTERN_READER(type, topic, suffix, dds_name) extern template class Reader<type>;
RQF_WIRE_TYPES(RQF_EXTERN_READER)
#undef RQF_EXTERN_READER

}  // namespace rqf::transport
