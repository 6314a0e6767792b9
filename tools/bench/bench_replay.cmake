# rqf-bench-replay: ReplayBuffer::Sample's time per update batch against the replay's size.
if(TARGET rqf_learner_core)
  add_executable(rqf-bench-replay bench_replay.cc cpu_info.cc)
  target_link_libraries(rqf-bench-replay PRIVATE rqf_learner_core CLI11::CLI11)
endif()
