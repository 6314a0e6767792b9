// The wire types of an rqf run: one row per type, the one place they are listed. Each row names the C++ type
// (generated from idl/*.idl by fastddsgen), the topic it travels on, that topic's DDS name after the run's
// prefix ("rqf/" + "params"), and the DDS type name its type support registers (the IDL's module::struct).
// Everything that enumerates wire types expands this table: Topic and TopicOf<T> here, TopicSuffix, the
// transport's type support and its Reader<T>/Writer<T> instantiations, and rqf-record's recording header.
// Each topic's QoS is DefaultQos (topic.h). topic_test checks the DDS type names against the type
// support.
//
// A new wire type: its IDL in idl/ (and idl/CMakeLists.txt), one row here, its DefaultQos case.
#pragma once

#include <string_view>

// X(C++ type, topic, topic suffix, DDS type name)
#define RQF_WIRE_TYPES(X)                                                 \
  X(TransitionBatch, kTransitions, "transitions", "rqf::TransitionBatch") \
  X(EpisodeReport, kEpisodes, "episodes", "rqf::EpisodeReport")           \
  X(Params, kParams, "params", "rqf::Params")                             \
  X(Control, kControl, "control", "rqf::Control")                         \
  X(ProcessHeartbeat, kStatus, "status", "rqf::ProcessHeartbeat")         \
  X(OperatorCommand, kCommand, "command", "rqf::OperatorCommand")         \
  X(CommandReply, kCommandReply, "command_reply", "rqf::CommandReply")

// The wire types (include "idl/params.h" etc. to build a sample).
namespace rqf {
#define RQF_DECLARE_WIRE_TYPE(type, topic, suffix, dds_name) class type;
RQF_WIRE_TYPES(RQF_DECLARE_WIRE_TYPE)
#undef RQF_DECLARE_WIRE_TYPE
}  // namespace rqf

namespace rqf::transport {

// The topics of an rqf run. Each carries exactly one wire type.
enum class Topic {
#define RQF_TOPIC_ENUMERATOR(type, topic, suffix, dds_name) topic,
  RQF_WIRE_TYPES(RQF_TOPIC_ENUMERATOR)
#undef RQF_TOPIC_ENUMERATOR
};

// Which topic a wire type travels on, its DDS name suffix and the DDS type name.
template <typename T>
struct TopicOf;
#define RQF_TOPIC_OF(type, topic, suffix, dds_name)            \
  template <>                                                  \
  struct TopicOf<type> {                                       \
    static constexpr Topic kTopic = Topic::topic;              \
    static constexpr std::string_view kSuffix = suffix;        \
    static constexpr std::string_view kDdsTypeName = dds_name; \
  };
RQF_WIRE_TYPES(RQF_TOPIC_OF)
#undef RQF_TOPIC_OF

// "transitions", "episodes", "params", "control", "status", "command", "command_reply".
constexpr std::string_view TopicSuffix(Topic topic) {
  switch (topic) {
#define RQF_TOPIC_SUFFIX(type, topic, suffix, dds_name) \
  case Topic::topic:                                    \
    return suffix;
    RQF_WIRE_TYPES(RQF_TOPIC_SUFFIX)
#undef RQF_TOPIC_SUFFIX
  }
  return "unknown";
}

}  // namespace rqf::transport
