#include "common/transport/dds_core.h"

#include <unistd.h>

#include <algorithm>
#include <limits>
#include <string>

#include <spdlog/spdlog.h>

#include <fastdds/dds/domain/DomainParticipantFactory.hpp>

namespace rqf::transport {

using eprosima::fastrtps::types::ReturnCode_t;

TransportStatus FromReturnCode(const ReturnCode_t& code, std::string_view what) {
  const std::string context(what);
  switch (code()) {
    case ReturnCode_t::RETCODE_OK:
      return TransportStatus::Ok();
    case ReturnCode_t::RETCODE_TIMEOUT:
      return TransportStatus(TransportCode::kTimeout, context + ": timed out");
    case ReturnCode_t::RETCODE_NO_DATA:
      return TransportStatus(TransportCode::kTimeout, context + ": no data");
    case ReturnCode_t::RETCODE_BAD_PARAMETER:
      return TransportStatus(TransportCode::kInvalidArgument, context + ": bad parameter");
    case ReturnCode_t::RETCODE_INCONSISTENT_POLICY:
      return TransportStatus(TransportCode::kInvalidArgument, context + ": inconsistent QoS policy");
    case ReturnCode_t::RETCODE_IMMUTABLE_POLICY:
      return TransportStatus(TransportCode::kInvalidArgument,
                             context + ": QoS policy cannot change once enabled");
    case ReturnCode_t::RETCODE_PRECONDITION_NOT_MET:
      return TransportStatus(TransportCode::kPreconditionNotMet, context + ": precondition not met");
    case ReturnCode_t::RETCODE_NOT_ENABLED:
      return TransportStatus(TransportCode::kPreconditionNotMet, context + ": entity not enabled");
    case ReturnCode_t::RETCODE_ALREADY_DELETED:
      return TransportStatus(TransportCode::kPreconditionNotMet, context + ": entity already deleted");
    case ReturnCode_t::RETCODE_ILLEGAL_OPERATION:
      return TransportStatus(TransportCode::kPreconditionNotMet, context + ": illegal operation");
    case ReturnCode_t::RETCODE_OUT_OF_RESOURCES:
      return TransportStatus(TransportCode::kOutOfResources, context + ": out of resources (history full)");
    case ReturnCode_t::RETCODE_UNSUPPORTED:
      return TransportStatus(TransportCode::kUnsupported, context + ": unsupported by Fast DDS");
    case ReturnCode_t::RETCODE_NOT_ALLOWED_BY_SECURITY:
      return TransportStatus(TransportCode::kPreconditionNotMet,
                             context + ": not allowed by DDS-Security permissions");
    case ReturnCode_t::RETCODE_ERROR:
    default:
      return TransportStatus(TransportCode::kInternal,
                             context + ": Fast DDS error (return code " + std::to_string(code()) + ")");
  }
}

eprosima::fastrtps::Duration_t ToDdsDuration(std::chrono::nanoseconds duration) {
  using eprosima::fastrtps::Duration_t;
  if (duration.count() <= 0) return Duration_t(0, 0);
  const int64_t seconds = duration.count() / 1'000'000'000;
  if (seconds >= std::numeric_limits<int32_t>::max()) return eprosima::fastrtps::c_TimeInfinite;
  return Duration_t(static_cast<int32_t>(seconds), static_cast<uint32_t>(duration.count() % 1'000'000'000));
}

int64_t ToNanoseconds(const eprosima::fastrtps::rtps::Time_t& time) { return time.to_ns(); }

namespace {

// Settings both ends of a topic share: history, limits, memory policy.
template <typename EndpointQos>
void SetCommonQos(const TopicQos& qos, int32_t max_samples, EndpointQos* out) {
  out->reliability().kind = qos.reliability == Reliability::kReliable ? dds::RELIABLE_RELIABILITY_QOS
                                                                      : dds::BEST_EFFORT_RELIABILITY_QOS;
  out->durability().kind = qos.durability == Durability::kTransientLocal ? dds::TRANSIENT_LOCAL_DURABILITY_QOS
                                                                         : dds::VOLATILE_DURABILITY_QOS;
  // One instance per topic (keyless types), so the per-instance limit is the topic's limit.
  out->resource_limits().max_instances = 1;
  if (qos.history == History::kKeepAll) {
    out->history().kind = dds::KEEP_ALL_HISTORY_QOS;
    out->resource_limits().max_samples = max_samples;
    out->resource_limits().max_samples_per_instance = max_samples;
  } else {
    out->history().kind = dds::KEEP_LAST_HISTORY_QOS;
    out->history().depth = qos.depth;
    out->resource_limits().max_samples = qos.depth;
    out->resource_limits().max_samples_per_instance = qos.depth;
  }
  out->resource_limits().allocated_samples = std::min<int32_t>(out->resource_limits().max_samples, 16);
  // The types have unbounded sequences, which fastddsgen sizes as 100 elements: payloads must grow.
  out->endpoint().history_memory_policy = eprosima::fastrtps::rtps::PREALLOCATED_WITH_REALLOC_MEMORY_MODE;
  // Data sharing needs bounded types; say so rather than leave it to Fast DDS's automatic choice.
  out->data_sharing().off();
}

}  // namespace

dds::DataWriterQos ToDataWriterQos(const TopicQos& qos) {
  dds::DataWriterQos out = dds::DATAWRITER_QOS_DEFAULT;
  SetCommonQos(qos, qos.writer_max_samples, &out);
  out.reliability().max_blocking_time = ToDdsDuration(kWriteBlockingSlice);
  out.publish_mode().kind =
      qos.asynchronous_publish ? dds::ASYNCHRONOUS_PUBLISH_MODE : dds::SYNCHRONOUS_PUBLISH_MODE;
  out.reliable_writer_qos().times.heartbeatPeriod = ToDdsDuration(qos.heartbeat_period);
  // Answer a reader's repair request at once rather than after the default 5 ms.
  out.reliable_writer_qos().times.nackResponseDelay = eprosima::fastrtps::Duration_t(0, 0);
  return out;
}

dds::DataReaderQos ToDataReaderQos(const TopicQos& qos) {
  dds::DataReaderQos out = dds::DATAREADER_QOS_DEFAULT;
  SetCommonQos(qos, qos.reader_max_samples, &out);
  // Acknowledge at once: lossless throughput is about history depth / this delay (5 ms by default).
  out.reliable_reader_qos().times.heartbeatResponseDelay = eprosima::fastrtps::Duration_t(0, 0);
  return out;
}

TransportStatus ParticipantCore::AcquireTopic(const std::string& name, dds::TypeSupport type,
                                              dds::Topic** topic) {
  std::lock_guard lock(mu_);
  auto it = topics_.find(name);
  if (it != topics_.end()) {
    if (it->second.topic->get_type_name() != type.get_type_name()) {
      return TransportStatus::InvalidArgument("topic " + name + " already carries type " +
                                              it->second.topic->get_type_name() + ", not " +
                                              type.get_type_name());
    }
    ++it->second.users;
    *topic = it->second.topic;
    return TransportStatus::Ok();
  }
  const std::string type_name = type.get_type_name();
  if (registered_types_.count(type_name) == 0) {
    TransportStatus status = FromReturnCode(type.register_type(participant), "register type " + type_name);
    if (!status.ok()) return status;
    registered_types_.insert(type_name);
  }
  dds::Topic* created = participant->create_topic(name, type_name, dds::TOPIC_QOS_DEFAULT);
  if (created == nullptr) {
    return TransportStatus::Internal("create topic " + name + " of type " + type_name + " failed");
  }
  topics_[name] = TopicEntry{created, 1};
  *topic = created;
  return TransportStatus::Ok();
}

void ParticipantCore::ReleaseTopic(const std::string& name) {
  std::lock_guard lock(mu_);
  auto it = topics_.find(name);
  if (it == topics_.end()) return;
  if (--it->second.users > 0) return;
  TransportStatus status =
      FromReturnCode(participant->delete_topic(it->second.topic), "delete topic " + name);
  if (!status.ok()) spdlog::warn("transport: {}", status.ToString());
  topics_.erase(it);
}

ParticipantCore::~ParticipantCore() {
  if (participant == nullptr) {
    if (participant_id_lock >= 0) ::close(participant_id_lock);
    return;
  }
  // Endpoints are gone (each held a reference to this core), so what is left is the topics, the
  // publisher and the subscriber: delete them, then the participant.
  TransportStatus status =
      FromReturnCode(participant->delete_contained_entities(), "delete entities of participant");
  if (!status.ok()) spdlog::warn("transport: {}", status.ToString());
  status = FromReturnCode(dds::DomainParticipantFactory::get_instance()->delete_participant(participant),
                          "delete participant");
  if (!status.ok()) spdlog::warn("transport: {}", status.ToString());
  if (participant_id_lock >= 0) ::close(participant_id_lock);
}

}  // namespace rqf::transport
