# rqf_transport: the one wrapper of Fast DDS (participant, typed writers and readers, topic QoS).
# Only this library includes Fast DDS headers; its public headers (participant.h, participant_flags.h,
# writer.h, reader.h, topic.h, transport_status.h) do not.
add_library(rqf_transport STATIC
  transport_status.cc
  topic.cc
  dds_core.cc
  participant.cc
  writer.cc
  reader.cc
  participant_flags.cc
  heartbeat.cc
  security_check.cc)
target_link_libraries(rqf_transport PUBLIC rqf_idl spdlog::spdlog PRIVATE fastrtps fastcdr CLI11::CLI11 Threads::Threads)
target_compile_definitions(rqf_transport PRIVATE RQF_DDS_PROFILES_DIR="${PROJECT_SOURCE_DIR}/deploy/profiles")
set_target_properties(rqf_transport PROPERTIES POSITION_INDEPENDENT_CODE ON)

# rqf_transport_config: the participant options of a run from its config's transport section, shared by
# every process of a run (learner, actors, launcher, recorder).
add_library(rqf_transport_config STATIC participant_config.cc run_endpoint.cc)
target_link_libraries(rqf_transport_config PUBLIC rqf_transport rqf_schemas PRIVATE rqf_atomic_file)
