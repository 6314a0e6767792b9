#include "learner/another_run_check.h"

#include <memory>
#include <vector>

#include "common/transport/heartbeat.h"
#include "common/transport/reader.h"
#include "common/transport/status_conversion.h"
#include "idl/control.h"

namespace rqf {

Status RefuseIfAnotherRunIsLive(const transport::ParticipantOptions& dds, const std::string& own_run_id,
                                std::chrono::milliseconds window) {
  if (window.count() <= 0) return Status::Ok();
  using Clock = std::chrono::steady_clock;
  std::unique_ptr<transport::Participant> participant;
  RQF_RETURN_IF_ERROR(transport::ToStatus(transport::Participant::Create(dds, &participant),
                                          "joining DDS to check for another run"));
  std::unique_ptr<transport::Reader<Control>> controls;
  std::unique_ptr<HeartbeatReader> heartbeats;
  RQF_RETURN_IF_ERROR(transport::ToStatus(transport::Reader<Control>::Create(*participant, &controls),
                                          "creating the control reader of the check for another run"));
  RQF_RETURN_IF_ERROR(transport::ToStatus(HeartbeatReader::Create(*participant, &heartbeats),
                                          "creating the status reader of the check for another run"));
  const auto deadline = Clock::now() + window;
  std::vector<Control> samples;
  std::vector<Heartbeat> beats;
  std::string other, who;
  while (other.empty() && Clock::now() < deadline) {
    if (controls->Take(4, std::chrono::milliseconds(50), &samples).ok()) {
      for (const Control& c : samples) {
        if (c.run_id() != own_run_id && !c.stop()) {
          other = c.run_id();
          who = "its learner is at episode " + std::to_string(c.global_episodes());
        }
      }
    }
    if (other.empty() && heartbeats->Take(64, std::chrono::milliseconds(0), &beats).ok()) {
      for (const Heartbeat& h : beats) {
        if (h.process_kind == uint8_t(ProcessKind::kLearner) && h.run_id != own_run_id &&
            h.state != uint8_t(ProcessState::kStopping)) {
          other = h.run_id;
          who = "its learner is pid " + std::to_string(h.pid) + " on host " + h.host;
        }
      }
    }
  }
  if (other.empty()) return Status::Ok();
  return InvalidArgumentError("another run ('" + other + "') is live on DDS domain " +
                              std::to_string(participant->domain_id()) + ", topic prefix '" +
                              participant->topic_prefix() + "' (" + who +
                              "): two runs there reject each other's samples and this one would never train. Give "
                              "this run its own --dds-domain or --dds-prefix, or stop the other run first");
}

}  // namespace rqf
