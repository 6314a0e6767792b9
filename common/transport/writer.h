#pragma once

#include <chrono>
#include <memory>
#include <string>

#include "common/transport/participant.h"
#include "common/transport/topic.h"
#include "common/transport/transport_status.h"

namespace rqf::transport {

class WriterCore;  // untyped, in writer.cc

// Publishes samples of one wire type T on its topic (TopicOf<T>), e.g. Writer<Params> on
// "<prefix>params". T is one of the wire types of wire_types.h.
//
// Delivery contract (for the default QoS of the topic):
//   - RELIABLE KEEP_ALL (transitions, episodes): every sample written while a reader is matched
//     reaches that reader once and in order, or Write() says it did not (kTimeout). A sample
//     written with no reader matched is not kept for later readers: wait for the reader first.
//     A reader whose process died blocks writes until DDS forgets it (its participant's lease:
//     5 s with the local profile, 10 s multihost); after that writes succeed with nobody to
//     receive them, so check MatchedReaders() before counting a write as delivered.
//   - RELIABLE TRANSIENT_LOCAL KEEP_LAST 1 (params, control): each reader, also one that joins
//     later, ends up with the newest sample; intermediate ones may be skipped. A writer that
//     replaces large samples faster than they travel starves its readers (each new sample evicts
//     one whose fragments are still in transit: measured, 2.3 MB Params written back to back
//     reached a reader at ~2 per second). Write the next Params only once WaitForAcknowledgments()
//     returned for the last one (then 2.3 MB took ~9 ms and a slow reader still got the newest).
//   - BEST_EFFORT (status): samples may be lost.
//
// Thread safety: all methods may be called from any thread, concurrently.
template <typename T>
class Writer {
 public:
  // Creates a writer of `participant`'s topic for T with `qos` (see DefaultQos).
  static TransportStatus Create(const Participant& participant, const TopicQos& qos,
                                std::unique_ptr<Writer>* writer);
  static TransportStatus Create(const Participant& participant, std::unique_ptr<Writer>* writer) {
    return Create(participant, DefaultQos<T>(), writer);
  }

  ~Writer();
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  // Publishes `sample`. On a KEEP_ALL topic whose history is full (readers have not acknowledged
  // writer_max_samples samples, typically because a reader's own history is full because its
  // application is not taking), blocks until there is room or `timeout` passes, then returns
  // kTimeout and the sample is NOT sent: the caller may retry, the sample is never dropped silently.
  // The wait is checked in steps of 10 ms, so it may exceed `timeout` by up to that much.
  // Never blocks on KEEP_LAST topics (the oldest sample is replaced).
  TransportStatus Write(const T& sample, std::chrono::nanoseconds timeout);

  // Readers currently matched (discovered, compatible QoS).
  int MatchedReaders() const;
  // Ok once at least `count` readers are matched; kTimeout if that does not happen within `timeout`.
  TransportStatus WaitForMatchedReaders(int count, std::chrono::nanoseconds timeout) const;
  // Ok once every sample written so far is acknowledged by every matched reliable reader (it is in
  // the reader's history; the application may not have taken it yet); kTimeout otherwise.
  TransportStatus WaitForAcknowledgments(std::chrono::nanoseconds timeout) const;

  // The DDS topic name, e.g. "rqf/transitions".
  const std::string& topic_name() const;

 private:
  explicit Writer(std::unique_ptr<WriterCore> core);
  std::unique_ptr<WriterCore> core_;
};

#define RQF_EXTERN_WRITER(type, topic, suffix, dds_name) extern template class Writer<type>;
RQF_WIRE_TYPES(RQF_EXTERN_WRITER)
#undef RQF_EXTERN_WRITER

}  // namespace rqf::transport
