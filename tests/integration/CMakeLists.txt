# Two-process tests of the DDS transport (label integration): the test binary subscribes and spawns
# a publisher executable; real Fast DDS between real processes, shared memory and loopback only.
add_executable(rqf_dds_test_publisher dds_test_publisher_main.cc)
target_link_libraries(rqf_dds_test_publisher PRIVATE rqf_transport_test_support CLI11::CLI11)

rqf_add_test(NAME dds_two_process_test SOURCES dds_two_process_test.cc child_process.cc
             LIBS rqf_transport_test_support LABELS integration TIMEOUT 300)
target_compile_definitions(dds_two_process_test PRIVATE
                           RQF_DDS_TEST_PUBLISHER="$<TARGET_FILE:rqf_dds_test_publisher>")
add_dependencies(dds_two_process_test rqf_dds_test_publisher)

# Interoperability: a Cyclone DDS reader, built from idl/status.idl by Cyclone's own idlc, reads what
# the Fast DDS wrapper writes. Only where Cyclone DDS is installed (deploy/setup.sh installs it).
find_package(CycloneDDS QUIET)
if(CycloneDDS_FOUND)
  enable_language(C)
  idlc_generate(TARGET rqf_cyclone_status_type FILES ${PROJECT_SOURCE_DIR}/idl/status.idl)
  add_executable(rqf_cyclone_status_reader cyclone_status_reader_main.c)
  target_link_libraries(rqf_cyclone_status_reader PRIVATE rqf_cyclone_status_type CycloneDDS::ddsc)
  set_source_files_properties(cyclone_status_reader_main.c PROPERTIES COMPILE_OPTIONS "-Wno-unused-parameter")

  rqf_add_test(NAME dds_cyclone_interop_test SOURCES dds_cyclone_interop_test.cc child_process.cc
               LIBS rqf_transport_test_support LABELS integration TIMEOUT 120)
  target_compile_definitions(dds_cyclone_interop_test PRIVATE
                             RQF_CYCLONE_STATUS_READER="$<TARGET_FILE:rqf_cyclone_status_reader>")
  add_dependencies(dds_cyclone_interop_test rqf_cyclone_status_reader)
else()
  message(STATUS "Cyclone DDS not found: dds_cyclone_interop_test is not built")
endif()

# The smoke run across network namespaces joined by veth pairs (learner + discovery server in one, actors
# in two others), UDP only, also with 10 % packet loss on the actor links, and under DDS-Security over TCP with
# the same loss. Needs root; skips without it.
rqf_add_test(NAME multihost_test SOURCES multihost_test.cc child_process.cc LABELS integration TIMEOUT 900)
target_compile_definitions(multihost_test PRIVATE RQF_LEARNER_BINARY="$<TARGET_FILE:rqf-learner>"
                           RQF_ACTOR_BINARY="$<TARGET_FILE:rqf-actor>" RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(multihost_test rqf-learner rqf-actor)

# The smoke run under DDS-Security on loopback (deploy/security/make-pki.sh's CA, identities, signed
# governance and permissions): enrolled actors train; actors without a certificate, without permissions or
# of another CA get nothing into the learner and read no weights.
# Also the pre-flight check of secure profiles (common/transport/security_check.h).
rqf_add_test(NAME security_test SOURCES security_test.cc child_process.cc LIBS rqf_transport LABELS integration
             TIMEOUT 600)
target_compile_definitions(security_test PRIVATE RQF_LEARNER_BINARY="$<TARGET_FILE:rqf-learner>"
                           RQF_ACTOR_BINARY="$<TARGET_FILE:rqf-actor>" RQF_CTL_BINARY="$<TARGET_FILE:rqf-ctl>"
                           RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(security_test rqf-learner rqf-actor rqf-ctl)

# Lost transitions do not deadlock a run: a learner that drops every 5th batch (its test hook) and one stopped
# with SIGSTOP for 8 s under rqf-launch both finish the (shortened) smoke run; shared memory and loopback only.
rqf_add_test(NAME lost_transitions_test SOURCES lost_transitions_test.cc child_process.cc LABELS integration
             TIMEOUT 600)
target_compile_definitions(lost_transitions_test PRIVATE RQF_LAUNCH_BINARY="$<TARGET_FILE:rqf-launch>"
                           RQF_LEARNER_BINARY="$<TARGET_FILE:rqf-learner>" RQF_ACTOR_BINARY="$<TARGET_FILE:rqf-actor>"
                           RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(lost_transitions_test rqf-launch rqf-learner rqf-actor)

# Two runs on one DDS domain and topic prefix: the second is refused at its start (exit 2), the first goes on.
rqf_add_test(NAME two_runs_test SOURCES two_runs_test.cc child_process.cc LABELS integration TIMEOUT 300)
target_compile_definitions(two_runs_test PRIVATE RQF_LAUNCH_BINARY="$<TARGET_FILE:rqf-launch>"
                           RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(two_runs_test rqf-launch rqf-learner rqf-actor)

# A run stopped and resumed without DDS flags rejoins the domain and prefix it was started on.
rqf_add_test(NAME resume_endpoint_test SOURCES resume_endpoint_test.cc child_process.cc LABELS integration
             TIMEOUT 400)
target_compile_definitions(resume_endpoint_test PRIVATE RQF_LAUNCH_BINARY="$<TARGET_FILE:rqf-launch>"
                           RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(resume_endpoint_test rqf-launch rqf-learner rqf-actor)

# An actor that hears no learner recreates its DDS participant and joins the learner once it is there.
rqf_add_test(NAME actor_rejoin_test SOURCES actor_rejoin_test.cc child_process.cc LABELS integration TIMEOUT 300)
target_compile_definitions(actor_rejoin_test PRIVATE RQF_LEARNER_BINARY="$<TARGET_FILE:rqf-learner>"
                           RQF_ACTOR_BINARY="$<TARGET_FILE:rqf-actor>" RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(actor_rejoin_test rqf-learner rqf-actor)
