#pragma once
// Private to common/transport: the Fast DDS entities behind Participant, Writer<T> and Reader<T>.
// This header and the .cc files of common/transport are the only code of rqf that sees Fast DDS.

#include <chrono>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <string_view>

#include <fastrtps/types/TypesBase.h>
#include <fastdds/dds/core/status/SubscriptionMatchedStatus.hpp>
#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>

#include "common/transport/topic.h"
#include "common/transport/transport_status.h"

namespace rqf::transport {

namespace dds = eprosima::fastdds::dds;

// The one translation of Fast DDS return codes; `what` says what was attempted ("write to rqf/params").
TransportStatus FromReturnCode(const eprosima::fastrtps::types::ReturnCode_t& code, std::string_view what);

// A std::chrono duration as a DDS duration (saturating at DDS's infinite for huge values).
eprosima::fastrtps::Duration_t ToDdsDuration(std::chrono::nanoseconds duration);

// Nanoseconds since the Unix epoch of an RTPS time stamp.
int64_t ToNanoseconds(const eprosima::fastrtps::rtps::Time_t& time);

// The DDS QoS of a writer / reader of a topic with `qos` (already validated).
dds::DataWriterQos ToDataWriterQos(const TopicQos& qos);
dds::DataReaderQos ToDataReaderQos(const TopicQos& qos);

// The time a blocked write() waits for room before it returns to Writer::Write, which then checks
// its own deadline and tries again.
constexpr std::chrono::milliseconds kWriteBlockingSlice{10};

// Owns the domain participant, one publisher, one subscriber and the topics in use. Writers and
// Readers hold a shared_ptr to it, so it is destroyed after the last endpoint.
struct ParticipantCore {
  ~ParticipantCore();

  // Returns the topic `name` of type `type` (registering the type on first use), counting one more
  // user; every successful call is matched by one ReleaseTopic(name).
  TransportStatus AcquireTopic(const std::string& name, dds::TypeSupport type, dds::Topic** topic);
  void ReleaseTopic(const std::string& name);

  int domain_id = 0;
  std::string topic_prefix;
  std::string profile;
  dds::DomainParticipant* participant = nullptr;
  dds::Publisher* publisher = nullptr;
  dds::Subscriber* subscriber = nullptr;
  // The lock that reserves the participant id on this host (participant.cc, ReserveParticipantId); -1 if
  // none. Released (closed) after the participant is deleted.
  int participant_id_lock = -1;

 private:
  struct TopicEntry {
    dds::Topic* topic = nullptr;
    int users = 0;
  };
  std::mutex mu_;
  std::map<std::string, TopicEntry> topics_;  // guarded by mu_
  std::set<std::string> registered_types_;    // guarded by mu_
};

}  // namespace rqf::transport
