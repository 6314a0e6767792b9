// MalfunctionWatch: the learner's use of its MalfunctionDetector (config `detection`, idl/config.proto). It turns
// every accepted transition batch into the detector's per-agent joint transitions (the hip and ankle angles before
// the step and velocities before and after it, from each agent's observation, and its recorded actions), passes on the training
// episodes' team returns, and at a detection gives the graph to apply: graph_on_detection, PAPER_AFTER of the
// named agent when that preset leaves the agent out (the default).
//
// Thread safety: Observe and OnEpisode may be called from any thread (one mutex).
#pragma once

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "common/learning/relational_graph.h"
#include "common/status.h"
#include "idl/config.pb.h"
#include "idl/transition_batch.h"
#include "learner/malfunction_detector.h"
#include "learner/replay_buffer.h"

namespace rqf {

// Where a joint's angle and angular velocity sit in an agent's observation: obs_index::kHipAngle, kAnkleAngle,
// kHipVelocity and kAnkleVelocity of actor/ant_env.h.
inline constexpr int kHipAngleIndex = 0;
inline constexpr int kAnkleAngleIndex = 1;
inline constexpr int kHipVelocityIndex = 2;
inline constexpr int kAnkleVelocityIndex = 3;

MalfunctionDetectorOptions DetectorOptionsFromConfig(const config::DetectionConfig& detection, int num_agents);

class MalfunctionWatch {
 public:
  // kInvalidArgument naming detection.graph_on_detection when its graph cannot be built.
  static StatusOr<std::unique_ptr<MalfunctionWatch>> Create(const config::DetectionConfig& detection,
                                                            const ReplayShape& shape);

  // One accepted batch, step by step, in the order the replay got it. REQUIRES: the batch has the shape.
  void Observe(const TransitionBatch& batch);

  // What the learner does about a detection: the graph to apply, and its name for the logs.
  struct GraphSwitch {
    Detection detection;
    RelationalGraph graph;
    std::string graph_name;  // "PAPER_AFTER(2)", or "edges" for an explicit edge list
  };
  // One finished training episode; the switch when the detector names an agent at it.
  std::optional<GraphSwitch> OnEpisode(int64_t global_episode, double team_return);
  // An operator repaired `agent`: the detector may name it again (MalfunctionDetector::Readmit).
  void Readmit(int agent);

 private:
  MalfunctionWatch(const config::DetectionConfig& detection, const ReplayShape& shape)
      : graph_on_detection_(detection.graph_on_detection()),
        shape_(shape),
        detector_(DetectorOptionsFromConfig(detection, shape.num_agents)),
        joints_(size_t(shape.num_agents)) {}

  // graph_on_detection for `agent`, and its name.
  StatusOr<std::pair<RelationalGraph, std::string>> GraphFor(int agent) const;

  const config::GraphConfig graph_on_detection_;
  const ReplayShape shape_;
  mutable std::mutex mu_;
  MalfunctionDetector detector_;       // guarded by mu_
  std::vector<JointTransition> joints_;  // guarded by mu_; scratch of Observe
};

}  // namespace rqf
