// ActorSink: where an actor's output goes -- the DDS writers in rqf-actor, the LearnerEngine in the
// in-process mode, a recorder in tests.
//
// The wire types are only declared here, so that the code that steps the env does not depend on the
// generated DDS headers.
#pragma once

namespace rqf {

class TransitionBatch;
class EpisodeReport;

class ActorSink {
 public:
  virtual ~ActorSink() = default;
  // Returns false if the item cannot be taken now (back-pressure); the actor then offers the same item
  // again later and sends nothing after it meanwhile (the order is kept).
  virtual bool Send(const TransitionBatch& batch) = 0;
  virtual bool Send(const EpisodeReport& report) = 0;
};

}  // namespace rqf
