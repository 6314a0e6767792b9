#include "common/transport/topic.h"

#include <string>

namespace rqf::transport {

TransportStatus TopicQos::Validate() const {
  if (history == History::kKeepLast && depth < 1) {
    return TransportStatus::InvalidArgument("TopicQos: KEEP_LAST needs depth >= 1, got " +
                                            std::to_string(depth));
  }
  if (history == History::kKeepAll) {
    if (reliability != Reliability::kReliable) {
      // Without acknowledgements a full KEEP_ALL history cannot drain: nothing ever frees it.
      return TransportStatus::InvalidArgument("TopicQos: KEEP_ALL needs RELIABLE reliability");
    }
    if (writer_max_samples < 1 || reader_max_samples < 1) {
      return TransportStatus::InvalidArgument(
          "TopicQos: KEEP_ALL needs writer_max_samples and reader_max_samples >= 1, got " +
          std::to_string(writer_max_samples) + " and " + std::to_string(reader_max_samples));
    }
  }
  if (reliability == Reliability::kReliable && heartbeat_period.count() <= 0) {
    return TransportStatus::InvalidArgument("TopicQos: heartbeat_period must be positive, got " +
                                            std::to_string(heartbeat_period.count()) + " ms");
  }
  return TransportStatus::Ok();
}

TopicQos DefaultQos(Topic topic) {
  TopicQos qos;
  switch (topic) {
    case Topic::kTransitions:
      qos.history = History::kKeepAll;
      qos.writer_max_samples = 64;
      qos.reader_max_samples = 256;
      break;
    case Topic::kEpisodes:
      qos.history = History::kKeepAll;
      qos.writer_max_samples = 256;
      qos.reader_max_samples = 1024;
      break;
    case Topic::kParams:
      qos.durability = Durability::kTransientLocal;
      qos.history = History::kKeepLast;
      qos.depth = 1;
      qos.asynchronous_publish = true;
      break;
    case Topic::kControl:
      qos.durability = Durability::kTransientLocal;
      qos.history = History::kKeepLast;
      qos.depth = 1;
      break;
    case Topic::kStatus:
      qos.reliability = Reliability::kBestEffort;
      qos.history = History::kKeepLast;
      qos.depth = 64;
      break;
    case Topic::kCommand:
    case Topic::kCommandReply:
      qos.history = History::kKeepLast;
      qos.depth = 32;
      break;
  }
  return qos;
}

}  // namespace rqf::transport
