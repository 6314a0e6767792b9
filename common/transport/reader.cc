#include "common/transport/reader.h"

#include <thread>

#include <spdlog/spdlog.h>

#include <fastdds/dds/core/status/BaseStatus.hpp>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>

#include "common/transport/dds_core.h"
#include "common/transport/dds_type_support.h"

namespace rqf::transport {
namespace {

using eprosima::fastrtps::types::ReturnCode_t;
using Clock = std::chrono::steady_clock;

std::string HexId(const dds::InstanceHandle_t& handle) {
  static constexpr char kDigits[] = "0123456789abcdef";
  std::string text;
  constexpr size_t kGuidBytes = 16;
  text.reserve(2 * kGuidBytes);
  for (size_t i = 0; i < kGuidBytes; ++i) {
    const auto byte = handle.value[i];
    text.push_back(kDigits[(byte >> 4) & 0xf]);
    text.push_back(kDigits[byte & 0xf]);
  }
  return text;
}

}  // namespace

// The untyped half of Reader<T>: one DataReader and the topic it reads.
class ReaderCore {
 public:
  static TransportStatus Create(std::shared_ptr<ParticipantCore> participant, const std::string& topic_name,
                                dds::TypeSupport type, const TopicQos& qos,
                                std::unique_ptr<ReaderCore>* out) {
    TransportStatus status = qos.Validate();
    if (!status.ok())
      return TransportStatus::InvalidArgument("reader of " + topic_name + ": " + status.message());
    dds::Topic* topic = nullptr;
    status = participant->AcquireTopic(topic_name, type, &topic);
    if (!status.ok()) return status;
    dds::DataReader* reader = participant->subscriber->create_datareader(topic, ToDataReaderQos(qos));
    if (reader == nullptr) {
      participant->ReleaseTopic(topic_name);
      return TransportStatus::Internal("create reader of " + topic_name +
                                       " failed (Fast DDS's messages say why)");
    }
    out->reset(new ReaderCore(std::move(participant), topic_name, reader));
    return TransportStatus::Ok();
  }

  ~ReaderCore() {
    TransportStatus status = FromReturnCode(participant_->subscriber->delete_datareader(reader_),
                                            "delete reader of " + topic_name_);
    if (!status.ok()) spdlog::warn("transport: {}", status.ToString());
    participant_->ReleaseTopic(topic_name_);
  }

  // Takes the oldest waiting sample into *data. Ok, kTimeout (nothing waiting) or an error.
  // Notifications without data (a writer went away) are skipped.
  TransportStatus TakeNext(void* data, SampleMeta* meta) {
    dds::SampleInfo info;
    while (true) {
      const ReturnCode_t code = reader_->take_next_sample(data, &info);
      if (code == ReturnCode_t::RETCODE_NO_DATA)
        return TransportStatus::Timeout(topic_name_ + ": no sample waiting");
      if (code != ReturnCode_t::RETCODE_OK) return FromReturnCode(code, "take from " + topic_name_);
      if (!info.valid_data) continue;
      if (meta != nullptr) {
        meta->source_timestamp_ns = ToNanoseconds(info.source_timestamp);
        meta->writer_id = HexId(info.publication_handle);
      }
      return TransportStatus::Ok();
    }
  }

  TransportStatus WaitForData(std::chrono::nanoseconds timeout) const {
    if (reader_->wait_for_unread_message(ToDdsDuration(timeout))) return TransportStatus::Ok();
    return TransportStatus::Timeout(
        topic_name_ + ": no sample within " +
        std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(timeout).count()) + " ms");
  }

  int MatchedWriters() const {
    dds::SubscriptionMatchedStatus status;
    if (reader_->get_subscription_matched_status(status) != ReturnCode_t::RETCODE_OK) return 0;
    return status.current_count;
  }

  TransportStatus WaitForMatchedWriters(int count, std::chrono::nanoseconds timeout) const {
    const Clock::time_point deadline = Clock::now() + timeout;
    while (MatchedWriters() < count) {
      if (Clock::now() >= deadline) {
        return TransportStatus::Timeout(topic_name_ + ": " + std::to_string(MatchedWriters()) + " of " +
                                        std::to_string(count) + " writers matched");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(2));
    }
    return TransportStatus::Ok();
  }

  int64_t SamplesLost() const {
    dds::SampleLostStatus status;
    if (reader_->get_sample_lost_status(status) != ReturnCode_t::RETCODE_OK) return 0;
    // Reading the status resets total_count_change, never total_count.
    return status.total_count;
  }

  const std::string& topic_name() const { return topic_name_; }

 private:
  ReaderCore(std::shared_ptr<ParticipantCore> participant, std::string topic_name, dds::DataReader* reader)
      : participant_(std::move(participant)), topic_name_(std::move(topic_name)), reader_(reader) {}

  std::shared_ptr<ParticipantCore> participant_;  // outlives reader_
  std::string topic_name_;
  dds::DataReader* reader_;
};

template <typename T>
TransportStatus Reader<T>::Create(const Participant& participant, const TopicQos& qos,
                                  std::unique_ptr<Reader>* reader) {
  std::unique_ptr<ReaderCore> core;
  TransportStatus status = ReaderCore::Create(participant.core(), participant.TopicName(TopicOf<T>::kSuffix),
                                              MakeTypeSupport<T>(), qos, &core);
  if (!status.ok()) return status;
  reader->reset(new Reader(std::move(core)));
  return TransportStatus::Ok();
}

template <typename T>
Reader<T>::Reader(std::unique_ptr<ReaderCore> core) : core_(std::move(core)) {}
template <typename T>
Reader<T>::~Reader() = default;

template <typename T>
TransportStatus Reader<T>::Take(std::size_t max_samples, std::chrono::nanoseconds timeout,
                                std::vector<T>* samples, std::vector<SampleMeta>* metas) {
  if (max_samples < 1)
    return TransportStatus::InvalidArgument("take from " + topic_name() + ": max_samples must be >= 1");
  samples->clear();
  if (metas != nullptr) metas->clear();
  TransportStatus status = core_->WaitForData(timeout);
  if (!status.ok()) return status;
  while (samples->size() < max_samples) {
    T sample;
    SampleMeta meta;
    status = core_->TakeNext(&sample, metas != nullptr ? &meta : nullptr);
    if (status.IsTimeout()) break;  // nothing more waiting
    if (!status.ok()) return status;
    samples->push_back(std::move(sample));
    if (metas != nullptr) metas->push_back(std::move(meta));
  }
  if (samples->empty()) return TransportStatus::Timeout(topic_name() + ": no sample with data arrived");
  return TransportStatus::Ok();
}

template <typename T>
TransportStatus Reader<T>::WaitForData(std::chrono::nanoseconds timeout) const {
  return core_->WaitForData(timeout);
}
template <typename T>
int Reader<T>::MatchedWriters() const {
  return core_->MatchedWriters();
}
template <typename T>
TransportStatus Reader<T>::WaitForMatchedWriters(int count, std::chrono::nanoseconds timeout) const {
  return core_->WaitForMatchedWriters(count, timeout);
}
template <typename T>
int64_t Reader<T>::SamplesLost() const {
  return core_->SamplesLost();
}
template <typename T>
const std::string& Reader<T>::topic_name() const {
  return core_->topic_name();
}

#define RQF_INSTANTIATE_READER(type, topic, suffix, dds_name) template class Reader<type>;
RQF_WIRE_TYPES(RQF_INSTANTIATE_READER)
#undef RQF_INSTANTIATE_READER

}  // namespace rqf::transport
