# tools/replay: rqf-replay, a recording (tools/record) played back into DDS or straight into a learner
# engine (offline), and the weights hash both compare by.
add_library(rqf_replay STATIC offline_replay.cc)
target_link_libraries(rqf_replay PUBLIC rqf_recording rqf_learner_engine)

add_executable(rqf-replay replay_main.cc)
target_link_libraries(rqf-replay PRIVATE rqf_process rqf_replay rqf_transport_config rqf_config CLI11::CLI11 spdlog::spdlog
                      Threads::Threads)
