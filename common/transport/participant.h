#pragma once

#include <memory>
#include <string>

#include "common/transport/transport_status.h"

namespace rqf::transport {

struct ParticipantCore;  // the Fast DDS entities, defined in dds_core.h

// How a process joins an rqf run's DDS domain.
struct ParticipantOptions {
  // DDS domain, 0..232. Two runs on one machine stay apart with different domain ids (or prefixes).
  int domain_id = 0;
  // Shown by DDS tools (fastdds discovery, Cyclone's ddsls), e.g. "rqf-learner" or "rqf-actor-3".
  std::string name = "rqf";
  // Prepended to every topic name: "rqf/" gives "rqf/params". Letters, digits, '_', '-' and '/'.
  std::string topic_prefix = "rqf/";
  // Transport profile: "local" (shared memory + UDP on loopback), "multihost" (UDP, discovery
  // server client), "builtin" (Fast DDS's defaults, or FASTRTPS_DEFAULT_PROFILES_FILE), or a path to
  // an XML file whose participant profile is named "rqf.<file stem>". Empty: $RQF_DDS_PROFILE, else
  // "local".
  std::string profile;
  // Folder of the named profiles (<name>.xml). Empty: $RQF_DDS_PROFILES_DIR, else the source tree's
  // deploy/profiles.
  std::string profiles_dir;
  // "IP:port" of a Fast DDS discovery server; when set, the participant is its client whatever the
  // profile says. Empty: $RQF_DISCOVERY_SERVER, else what the profile says.
  std::string discovery_server;

  // Ok iff the fields are well formed (domain id range, prefix characters, server address syntax).
  // Does not look at the environment or the files.
  TransportStatus Validate() const;
};

// One process's membership of the DDS domain: loads the XML profile, creates the domain participant
// and its publisher and subscriber, and owns the topics that its Writers and Readers share.
//
// Lifetime: Writers and Readers keep the underlying entities alive, so they may be destroyed before
// or after their Participant; the Fast DDS entities are always torn down endpoint -> topic ->
// publisher/subscriber -> participant, when the last of them goes.
//
// Thread safety: all methods may be called from any thread.
class Participant {
 public:
  // Creates a participant from `options` (after resolving the environment fallbacks). On success
  // sets *participant; on failure returns a status that names the profile file, profile name or
  // field at fault and leaves *participant untouched.
  static TransportStatus Create(const ParticipantOptions& options, std::unique_ptr<Participant>* participant);

  ~Participant();
  Participant(const Participant&) = delete;
  Participant& operator=(const Participant&) = delete;

  int domain_id() const;
  const std::string& topic_prefix() const;
  // The profile actually used, e.g. "local" or "/etc/rqf/site.xml".
  const std::string& profile() const;
  // The full DDS name of a topic of this participant, e.g. "rqf/params".
  std::string TopicName(std::string_view suffix) const;

  // For Writer<T> and Reader<T>.
  const std::shared_ptr<ParticipantCore>& core() const { return core_; }

 private:
  explicit Participant(std::shared_ptr<ParticipantCore> core);
  std::shared_ptr<ParticipantCore> core_;
};

// The options with every empty field resolved from the environment and the defaults, as Create()
// uses them. Exposed so a process can log what it will use.
ParticipantOptions ResolveParticipantOptions(const ParticipantOptions& options);

// Stops Fast DDS's logging thread and its consumer, which writes to spdlog: call it at the end of main, after
// the last participant is gone and before spdlog::shutdown(), or the thread may log into a destroyed logger.
void StopDdsLogging();

}  // namespace rqf::transport
