# rqf_learner_core: what the learner holds besides the learning core — replay, rate limiting, the
# experiment schedule — free of DDS so that it is testable in one process.
add_library(rqf_learner_core
  episode_chains.cc
  replay_buffer.cc
  rate_limiter.cc
)
target_link_libraries(rqf_learner_core PUBLIC rqf_core)

# rqf_learner_engine: the whole learner without a transport (learner/learner_engine.h): sample
# validation, schedule, epsilon, evaluation bookkeeping, metrics CSVs and checkpoints. It uses the plain
# data classes generated from idl/*.idl (rqf_idl) as its inputs and outputs, and no DDS entity; the DDS
# process and the in-process mode are thin shells around it.
find_package(Protobuf REQUIRED)
add_library(rqf_learner_state STATIC learner_state.proto)
protobuf_generate(TARGET rqf_learner_state LANGUAGE cpp IMPORT_DIRS ${CMAKE_CURRENT_SOURCE_DIR}
                  PROTOC_OUT_DIR ${PROJECT_BINARY_DIR}/learner)
target_include_directories(rqf_learner_state PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(rqf_learner_state PUBLIC protobuf::libprotobuf)
target_compile_options(rqf_learner_state PRIVATE -Wno-extra -Wno-unused-parameter)

# rqf_run_identity: a run directory's id and where a new run goes (learner/run_identity.h), for every entry point
# (rqf-learner, rqf-launch, rqf-train) without the engine.
add_library(rqf_run_identity STATIC run_identity.cc)
target_link_libraries(rqf_run_identity PUBLIC rqf_atomic_file)

add_library(rqf_learner_engine STATIC
  actor_ledger.cc
  checksummed_file.cc
  csv_writer.cc
  epsilon_schedule.cc
  evaluation_rounds.cc
  experiment_schedule.cc
  learner_checkpoint.cc
  learner_engine.cc
  learner_metrics.cc
  malfunction_detector.cc
  malfunction_watch.cc
  operator_command.cc
  log_throttle.cc
  replay_snapshot.cc
  round_statistics.cc
  sample_validator.cc
  team_learner.cc
  weights_hash.cc
)
target_link_libraries(rqf_learner_engine PUBLIC rqf_learner_core rqf_learner_state rqf_config rqf_config_specs rqf_schemas rqf_idl
                      rqf_atomic_file rqf_run_identity spdlog::spdlog)
# zlib's crc32() checksums the checkpoint files (learner/checksummed_file.h).
find_package(ZLIB REQUIRED)
target_link_libraries(rqf_learner_engine PRIVATE ZLIB::ZLIB)

# rqf_learner_process: the DDS shell around the engine (learner/learner_process.h), kept apart from main so
# that it is testable; rqf-learner is the process.
add_library(rqf_learner_process STATIC
  another_run_check.cc
  learner_process.cc
)
target_link_libraries(rqf_learner_process PUBLIC rqf_learner_engine rqf_transport rqf_transport_config rqf_atomic_file spdlog::spdlog)

add_executable(rqf-learner learner_main.cc)
target_link_libraries(rqf-learner PRIVATE rqf_learner_process rqf_config rqf_process CLI11::CLI11 Threads::Threads)
