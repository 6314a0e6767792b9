#include "common/transport/participant.h"

#include <fcntl.h>
#include <netinet/in.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <set>
#include <string>

#include <spdlog/spdlog.h>

#include <fastdds/rtps/attributes/ServerAttributes.h>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/domain/qos/DomainParticipantQos.hpp>
#include <fastdds/dds/log/Log.hpp>

#include "common/transport/dds_core.h"
#include "common/transport/security_check.h"

#ifndef RQF_DDS_PROFILES_DIR
#define RQF_DDS_PROFILES_DIR "deploy/profiles"
#endif

#if defined(__SANITIZE_ADDRESS__)
// Debian's libfastrtps 2.9 deletes a reader of its liveliness protocol through a base pointer whose
// size differs (RTPSReader::~RTPSReader from WLP::~WLP, on every participant deletion), which
// AddressSanitizer reports as new-delete-type-mismatch and aborts. The fault is inside the library;
// every process that links the transport gets this one check off, all others stay on (and
// ASAN_OPTIONS still overrides it).
extern "C" const char* __asan_default_options() { return "new_delete_type_mismatch=0"; }
#endif

namespace rqf::transport {
namespace {

constexpr int kMaxDomainId = 232;  // the largest id whose RTPS ports fit in 16 bits

// Fast DDS logs through its own thread to stdout; this sends its warnings and errors to spdlog.
class SpdlogConsumer : public dds::LogConsumer {
 public:
  void Consume(const dds::Log::Entry& entry) override {
    // Fast DDS's log thread can outlive spdlog (spdlog::shutdown() at the end of main drops the loggers).
    if (spdlog::default_logger_raw() == nullptr) return;
    const char* category = entry.context.category != nullptr ? entry.context.category : "";
    // A full KEEP_ALL writer history is back-pressure working as designed (Writer::Write retries
    // until its timeout and then reports it): not worth a warning per attempt.
    if (entry.message.rfind("Attempting to add Data to Full WriterCache", 0) == 0) {
      spdlog::debug("fastdds [{}] {}", category, entry.message);
      return;
    }
    if (ThrottleChatty(category, entry.message)) return;
    switch (entry.kind) {
      case dds::Log::Kind::Error:
        spdlog::error("fastdds [{}] {}", category, entry.message);
        break;
      case dds::Log::Kind::Warning:
        spdlog::warn("fastdds [{}] {}", category, entry.message);
        break;
      case dds::Log::Kind::Info:
        spdlog::debug("fastdds [{}] {}", category, entry.message);
        break;
    }
  }

 private:
  // Warnings that come by the thousand for something the reliable streams repair by themselves: the first of
  // each kind is logged with what it means, the rest counted every 30 s.
  //   Over TCP the listening side (the learner) also sends to locators of peers that only connect (the
  //   actors) and that it has no channel to, ~2,000 a second in the netns rehearsal, while every transition
  //   and the weights still arrive (deploy/netns-rehearsal.sh --secure --secure-transport tcp).
  //   Under DDS-Security a sample to or from a peer whose keys have not arrived yet is dropped (~500 at each
  //   start of the secure smoke run).
  struct Chatty {
    const char* prefix;
    const char* meaning;
    int64_t count = 0;
    std::chrono::steady_clock::time_point last_report{};
  };
  bool ThrottleChatty(const char* category, const std::string& message) {
    for (Chatty& kind : chatty_) {
      if (message.rfind(kind.prefix, 0) != 0) continue;
      const auto now = std::chrono::steady_clock::now();
      if (++kind.count == 1) {
        spdlog::warn("fastdds [{}] {} ({}; further ones are counted every 30 s)", category, message, kind.meaning);
        kind.last_report = now;
      } else if (now - kind.last_report >= std::chrono::seconds(30)) {
        spdlog::info("fastdds [{}] {} so far: \"{}\"", category, kind.count, kind.prefix);
        kind.last_report = now;
      } else {
        spdlog::debug("fastdds [{}] {}", category, message);
      }
      return true;
    }
    return false;
  }
  // Fast DDS calls Consume from its one log thread.
  std::array<Chatty, 2> chatty_ = {
      Chatty{"SEND [RTPS] Failed: Not connect",
             "a send to a TCP peer without a channel, dropped; a reliable topic resends it"},
      Chatty{"No key material yet", "a sample before the peer's keys arrived, dropped; a reliable topic "
                                    "resends it"}};
};

// Fast DDS 2.9 delivers between participants of one process by direct calls ("intraprocess
// delivery"). On that path a sample that a full KEEP_ALL reader rejects is never sent again: the
// writer waits for its acknowledgement forever and the stream stops (measured in
// writer_reader_test). Between processes the reader asks for it again once it has room. Back-pressure
// without loss is the transitions topic's contract, so every rqf process turns the shortcut off.
// It is a library-wide setting, hence here rather than in one profile.
constexpr char kLibrarySettingsXml[] =
    "<?xml version=\"1.0\" encoding=\"UTF-8\"?>"
    "<dds xmlns=\"http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles\">"
    "<library_settings><intraprocess_delivery>OFF</intraprocess_delivery></library_settings>"
    "</dds>";

// Process-wide Fast DDS set-up, done once: the log route, the default profiles file (which Fast
// DDS reads only if asked before the first QoS is taken from the factory) and the library settings.
void InitialiseFastDdsOnce() {
  static std::once_flag once;
  std::call_once(once, [] {
    dds::Log::ClearConsumers();
    dds::Log::RegisterConsumer(std::make_unique<SpdlogConsumer>());
    dds::Log::SetVerbosity(dds::Log::Kind::Warning);
    auto* factory = dds::DomainParticipantFactory::get_instance();
    factory->load_profiles();
    if (factory->load_XML_profiles_string(kLibrarySettingsXml, sizeof(kLibrarySettingsXml) - 1) !=
        eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
      spdlog::error(
          "transport: could not turn off Fast DDS intraprocess delivery; back-pressure between "
          "participants of this process may lose samples");
    }
  });
}

}  // namespace

void StopDdsLogging() {
  dds::Log::Flush();
  dds::Log::KillThread();
  dds::Log::ClearConsumers();
}

namespace {

// Loads an XML profiles file unless this process already did (Fast DDS keeps profiles globally).
TransportStatus LoadProfilesFileOnce(const std::string& path) {
  static std::mutex mu;
  static std::set<std::string> loaded;
  std::lock_guard lock(mu);
  if (loaded.count(path) != 0) return TransportStatus::Ok();
  auto code = dds::DomainParticipantFactory::get_instance()->load_XML_profiles_file(path);
  if (code != eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    return TransportStatus::InvalidArgument("Fast DDS could not parse the XML profiles file " + path +
                                            " (its messages above say where)");
  }
  loaded.insert(path);
  return TransportStatus::Ok();
}

std::string EnvOr(const char* name, const std::string& fallback) {
  const char* value = std::getenv(name);
  return (value != nullptr && *value != '\0') ? std::string(value) : fallback;
}

bool IsPrefixChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-' ||
         c == '/';
}

// Fills `qos` from the resolved profile: the built-in defaults, or the participant profile
// "rqf.<stem>" of the profile's XML file.
TransportStatus ParticipantQosFromProfile(const ParticipantOptions& options, dds::DomainParticipantQos* qos) {
  auto* factory = dds::DomainParticipantFactory::get_instance();
  if (options.profile == "builtin") {
    return FromReturnCode(factory->get_default_participant_qos(*qos), "read the default participant QoS");
  }
  std::filesystem::path file = options.profile;
  if (file.extension() != ".xml")
    file = std::filesystem::path(options.profiles_dir) / (options.profile + ".xml");
  std::error_code error;
  if (!std::filesystem::is_regular_file(file, error)) {
    return TransportStatus::NotFound(
        "DDS profile '" + options.profile + "': no file " + file.string() +
        " (set --dds-profile / RQF_DDS_PROFILE to local, multihost, builtin or an "
        "XML path; RQF_DDS_PROFILES_DIR to the folder of the named ones)");
  }
  const std::string path = std::filesystem::absolute(file, error).lexically_normal().string();
  TransportStatus status = LoadProfilesFileOnce(path);
  if (!status.ok()) return status;
  const std::string profile_name = "rqf." + file.stem().string();
  if (factory->get_participant_qos_from_profile(profile_name, *qos) !=
      eprosima::fastrtps::types::ReturnCode_t::RETCODE_OK) {
    return TransportStatus::NotFound("XML profiles file " + path + " has no <participant profile_name=\"" +
                                     profile_name + "\">");
  }
  return TransportStatus::Ok();
}

// The RTPS well-known ports of participant `id` in `domain` (the specification's defaults: PB 7400, DG 250,
// PG 2, d1 10, d3 11): its metatraffic and user unicast ports. Fast DDS's shared-memory transport names its
// port segments after the same numbers (/dev/shm/fastrtps_port<N>).
int MetatrafficUnicastPort(int domain, int id) { return 7400 + 250 * domain + 10 + 2 * id; }
int UserUnicastPort(int domain, int id) { return 7400 + 250 * domain + 11 + 2 * id; }

bool UdpPortFree(int port) {
  const int fd = socket(AF_INET, SOCK_DGRAM, 0);
  if (fd < 0) return false;
  sockaddr_in address{};
  address.sin_family = AF_INET;
  address.sin_addr.s_addr = htonl(INADDR_ANY);
  address.sin_port = htons(uint16_t(port));
  const bool free = bind(fd, reinterpret_cast<const sockaddr*>(&address), sizeof(address)) == 0;
  close(fd);
  return free;
}

// A lock that a live process holds on participant id `id` of `domain` on this host: an flock on
// /dev/shm/rqf_participant_d<domain>_p<id>.lock (or under /tmp). The fd, or -1 if another process holds it or
// the file cannot be opened.
int LockParticipantId(int domain, int id) {
  const std::filesystem::path dir = std::filesystem::is_directory("/dev/shm") ? "/dev/shm" : "/tmp";
  const std::string path =
      (dir / ("rqf_participant_d" + std::to_string(domain) + "_p" + std::to_string(id) + ".lock")).string();
  // An existing file is opened without O_CREAT: with fs.protected_regular, O_CREAT on another user's file in
  // a sticky directory fails even where its mode lets everyone open it.
  int fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0 && errno == ENOENT) {
    fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      (void)::fchmod(fd,
                     0666);  // so that other users' processes can open it (the umask may have narrowed it)
    } else if (errno == EEXIST) {
      fd = ::open(path.c_str(), O_RDWR | O_CLOEXEC);  // created by another process meanwhile
    }
  }
  if (fd < 0) return -1;
  if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
    ::close(fd);
    return -1;
  }
  return fd;
}

// The participant id to ask for, with the lock that reserves it (*lock; -1 if none): the lowest id that no
// live process on this host has reserved, whose unicast ports no live process holds, and whose shared-memory
// port no process (live or dead) has left in /dev/shm. Fast DDS's own choice is the lowest id with free UDP
// ports, which is the id of a process that was just killed: a restarted process then takes over the dead
// one's shared-memory ports, and Fast DDS 2.9 delivers nothing through them to the peers that still hold the
// old ones, for tens of seconds (seen with a learner killed and resumed). The reservation is for TCP: its
// transport binds no port per participant, so every TCP participant found every id free and took id 0; two
// clients of one host with one id have the same locators (logical ports), and one of them heard nothing (seen
// as a secure actor that never joined, its new participant neither). It also closes the race between two
// processes that check the same free id at once. -1 (Fast DDS decides) if every id is taken.
int32_t FreshParticipantId(int domain, int* lock) {
  constexpr int kMaxParticipantId = 119;  // higher ids' ports leave the domain's port range
  *lock = -1;
  for (int id = 0; id <= kMaxParticipantId; ++id) {
    const std::string shm_port = "/dev/shm/fastrtps_port" + std::to_string(UserUnicastPort(domain, id));
    std::error_code error;
    if (std::filesystem::exists(shm_port, error)) continue;
    const int fd = LockParticipantId(domain, id);
    if (fd < 0) continue;
    if (!UdpPortFree(MetatrafficUnicastPort(domain, id)) || !UdpPortFree(UserUnicastPort(domain, id))) {
      ::close(fd);
      continue;
    }
    *lock = fd;
    return id;
  }
  return -1;
}

}  // namespace

TransportStatus ParticipantOptions::Validate() const {
  if (domain_id < 0 || domain_id > kMaxDomainId) {
    return TransportStatus::InvalidArgument("DDS domain id must be in [0, " + std::to_string(kMaxDomainId) +
                                            "], got " + std::to_string(domain_id));
  }
  if (topic_prefix.empty()) return TransportStatus::InvalidArgument("DDS topic prefix must not be empty");
  for (char c : topic_prefix) {
    if (!IsPrefixChar(c)) {
      return TransportStatus::InvalidArgument("DDS topic prefix '" + topic_prefix + "' has the character '" +
                                              std::string(1, c) + "'; allowed: letters, digits, _ - /");
    }
  }
  if (name.empty()) return TransportStatus::InvalidArgument("DDS participant name must not be empty");
  if (!discovery_server.empty()) {
    eprosima::fastdds::rtps::RemoteServerList_t servers;
    if (!eprosima::fastdds::rtps::load_environment_server_info(discovery_server, servers) ||
        servers.empty()) {
      return TransportStatus::InvalidArgument("discovery server '" + discovery_server +
                                              "' is not of the form IP:port (e.g. 127.0.0.1:11811)");
    }
  }
  return TransportStatus::Ok();
}

ParticipantOptions ResolveParticipantOptions(const ParticipantOptions& options) {
  ParticipantOptions resolved = options;
  if (resolved.profile.empty()) resolved.profile = EnvOr("RQF_DDS_PROFILE", "local");
  if (resolved.profiles_dir.empty())
    resolved.profiles_dir = EnvOr("RQF_DDS_PROFILES_DIR", RQF_DDS_PROFILES_DIR);
  if (resolved.discovery_server.empty()) resolved.discovery_server = EnvOr("RQF_DISCOVERY_SERVER", "");
  return resolved;
}

TransportStatus Participant::Create(const ParticipantOptions& unresolved, std::unique_ptr<Participant>* out) {
  const ParticipantOptions options = ResolveParticipantOptions(unresolved);
  TransportStatus status = options.Validate();
  if (!status.ok()) return status;
  InitialiseFastDdsOnce();

  dds::DomainParticipantQos qos;
  status = ParticipantQosFromProfile(options, &qos);
  if (!status.ok()) return status;
  // A secure profile's certificates and signed documents are checked first: Fast DDS says only "Problem
  // creating RTPSParticipant" about any of their mistakes.
  if (options.profile.size() > 4 && options.profile.compare(options.profile.size() - 4, 4, ".xml") == 0) {
    status = CheckSecurityProfile(options.profile);
    if (!status.ok()) return status;
  }
  qos.name(options.name);
  int participant_id_lock = -1;
  if (qos.wire_protocol().participant_id < 0) {
    qos.wire_protocol().participant_id = FreshParticipantId(options.domain_id, &participant_id_lock);
  } else {
    // An id the profile sets: reserved as well, so that no fresh id takes it; another process may hold it.
    participant_id_lock = LockParticipantId(options.domain_id, qos.wire_protocol().participant_id);
    if (participant_id_lock < 0) {
      spdlog::warn("transport: participant id {} of profile '{}' is already taken on this host in domain {}",
                   qos.wire_protocol().participant_id, options.profile, options.domain_id);
    }
  }
  if (!options.discovery_server.empty()) {
    auto& discovery = qos.wire_protocol().builtin.discovery_config;
    discovery.m_DiscoveryServers.clear();
    eprosima::fastdds::rtps::load_environment_server_info(options.discovery_server,
                                                          discovery.m_DiscoveryServers);
    discovery.discoveryProtocol = eprosima::fastrtps::rtps::DiscoveryProtocol_t::CLIENT;
  }

  auto core = std::make_shared<ParticipantCore>();
  core->participant_id_lock = participant_id_lock;
  core->domain_id = options.domain_id;
  core->topic_prefix = options.topic_prefix;
  core->profile = options.profile;
  core->participant = dds::DomainParticipantFactory::get_instance()->create_participant(
      static_cast<dds::DomainId_t>(options.domain_id), qos);
  if (core->participant == nullptr) {
    return TransportStatus::Internal("create DDS participant '" + options.name + "' in domain " +
                                     std::to_string(options.domain_id) + " with profile '" + options.profile +
                                     "' failed (Fast DDS's messages above say why)");
  }
  core->publisher = core->participant->create_publisher(dds::PUBLISHER_QOS_DEFAULT);
  core->subscriber = core->participant->create_subscriber(dds::SUBSCRIBER_QOS_DEFAULT);
  if (core->publisher == nullptr || core->subscriber == nullptr) {
    return TransportStatus::Internal("create publisher/subscriber of participant '" + options.name +
                                     "' failed");
  }
  spdlog::debug("transport: participant '{}' (id {}) in domain {} with profile '{}', topics {}*",
                options.name, qos.wire_protocol().participant_id, options.domain_id, options.profile,
                options.topic_prefix);
  out->reset(new Participant(std::move(core)));
  return TransportStatus::Ok();
}

Participant::Participant(std::shared_ptr<ParticipantCore> core) : core_(std::move(core)) {}
Participant::~Participant() = default;

int Participant::domain_id() const { return core_->domain_id; }
const std::string& Participant::topic_prefix() const { return core_->topic_prefix; }
const std::string& Participant::profile() const { return core_->profile; }
std::string Participant::TopicName(std::string_view suffix) const {
  return core_->topic_prefix + std::string(suffix);
}

}  // namespace rqf::transport
