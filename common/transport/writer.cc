#include "common/transport/writer.h"

#include <thread>

#include <spdlog/spdlog.h>

#include <fastdds/dds/core/status/PublicationMatchedStatus.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>

#include "common/transport/dds_core.h"
#include "common/transport/dds_type_support.h"

namespace rqf::transport {

using eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;

// The untyped half of Writer<T>: one DataWriter and the topic it writes.
class WriterCore {
 public:
  static TransportStatus Create(std::shared_ptr<ParticipantCore> participant, const std::string& topic_name,
                                dds::TypeSupport type, const TopicQos& qos,
                                std::unique_ptr<WriterCore>* out) {
    TransportStatus status = qos.Validate();
    if (!status.ok())
      return TransportStatus::InvalidArgument("writer of " + topic_name + ": " + status.message());
    dds::Topic* topic = nullptr;
    status = participant->AcquireTopic(topic_name, type, &topic);
    if (!status.ok()) return status;
    dds::DataWriter* writer = participant->publisher->create_datawriter(topic, ToDataWriterQos(qos));
    if (writer == nullptr) {
      participant->ReleaseTopic(topic_name);
      return TransportStatus::Internal("create writer of " + topic_name +
                                       " failed (Fast DDS's messages say why)");
    }
    out->reset(new WriterCore(std::move(participant), topic_name, qos, writer));
    return TransportStatus::Ok();
  }

  ~WriterCore() {
    TransportStatus status = FromReturnCode(participant_->publisher->delete_datawriter(writer_),
                                            "delete writer of " + topic_name_);
    if (!status.ok()) spdlog::warn("transport: {}", status.ToString());
    participant_->ReleaseTopic(topic_name_);
  }

  TransportStatus Write(void* sample, std::chrono::nanoseconds timeout) {
    const Clock::time_point start = Clock::now();
    const Clock::time_point deadline = start + timeout;
    while (true) {
      const Clock::time_point attempt = Clock::now();
      const ReturnCode_t code = writer_->write(sample, dds::HANDLE_NIL);
      if (code == ReturnCode_t::RETCODE_OK) return TransportStatus::Ok();
      // A full KEEP_ALL history makes write() wait kWriteBlockingSlice for an acknowledgement and then
      // fail with TIMEOUT (or OUT_OF_RESOURCES): the sample was not taken, so trying again is safe.
      const bool history_full =
          code == ReturnCode_t::RETCODE_TIMEOUT || code == ReturnCode_t::RETCODE_OUT_OF_RESOURCES;
      if (!history_full || qos_.history != History::kKeepAll)
        return FromReturnCode(code, "write to " + topic_name_);
      const Clock::time_point now = Clock::now();
      if (now >= deadline) {
        const auto waited = std::chrono::duration_cast<std::chrono::milliseconds>(now - start).count();
        return TransportStatus::Timeout("write to " + topic_name_ + ": " +
                                        std::to_string(qos_.writer_max_samples) +
                                        " samples still unacknowledged after " + std::to_string(waited) +
                                        " ms (readers are not taking); the sample was not sent");
      }
      // If write() failed without waiting, do not spin.
      if (now - attempt < std::chrono::milliseconds(1))
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  }

  int MatchedReaders() const {
    dds::PublicationMatchedStatus status;
    if (writer_->get_publication_matched_status(status) != ReturnCode_t::RETCODE_OK) return 0;
    return status.current_count;
  }

  TransportStatus WaitForMatchedReaders(int count, std::chrono::nanoseconds timeout) const {
    const Clock::time_point deadline = Clock::now() + timeout;
    while (MatchedReaders() < count) {
      if (Clock::now() >= deadline) {
        return TransportStatus::Timeout(topic_name_ + ": " + std::to_string(MatchedReaders()) + " of " +
                                        std::to_string(count) + " readers matched");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return TransportStatus::Ok();
  }

  TransportStatus WaitForAcknowledgments(std::chrono::nanoseconds timeout) const {
    return FromReturnCode(writer_->wait_for_acknowledgments(ToDdsDuration(timeout)),
                          "wait for acknowledgements on " + topic_name_);
  }

  const std::string& topic_name() const { return topic_name_; }

 private:
  WriterCore(std::shared_ptr<ParticipantCore> participant, std::string topic_name, const TopicQos& qos,
             dds::DataWriter* writer)
      : participant_(std::move(participant)),
        topic_name_(std::move(topic_name)),
        qos_(qos),
        writer_(writer) {}

  std::shared_ptr<ParticipantCore> participant_;  // outlives writer_
  std::string topic_name_;
  TopicQos qos_;
  dds::DataWriter* writer_;
};

template <typename T>
TransportStatus Writer<T>::Create(const Participant& participant, const TopicQos& qos,
                                  std::unique_ptr<Writer>* writer) {
  std::unique_ptr<WriterCore> core;
  TransportStatus status = WriterCore::Create(participant.core(), participant.TopicName(TopicOf<T>::kSuffix),
                                              MakeTypeSupport<T>(), qos, &core);
  if (!status.ok()) return status;
  writer->reset(new Writer(std::move(core)));
  return TransportStatus::Ok();
}

template <typename T>
Writer<T>::Writer(std::unique_ptr<WriterCore> core) : core_(std::move(core)) {}
template <typename T>
Writer<T>::~Writer() = default;

template <typename T>
TransportStatus Writer<T>::Write(const T& sample, std::chrono::nanoseconds timeout) {
  // Fast DDS's write() takes a non-const pointer but only serialises the sample.
  return core_->Write(const_cast<T*>(&sample), timeout);
}

template <typename T>
int Writer<T>::MatchedReaders() const {
  return core_->MatchedReaders();
}
template <typename T>
TransportStatus Writer<T>::WaitForMatchedReaders(int count, std::chrono::nanoseconds timeout) const {
  return core_->WaitForMatchedReaders(count, timeout);
}
template <typename T>
TransportStatus Writer<T>::WaitForAcknowledgments(std::chrono::nanoseconds timeout) const {
  return core_->WaitForAcknowledgments(timeout);
}
template <typename T>
const std::string& Writer<T>::topic_name() const {
  return core_->topic_name();
}

#define RQF_INSTANTIATE_WRITER(type, topic, suffix, dds_name) template class Writer<type>;
RQF_WIRE_TYPES(RQF_INSTANTIATE_WRITER)
#undef RQF_INSTANTIATE_WRITER

}  // namespace rqf::transport
