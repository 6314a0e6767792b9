# tools/train: the in-process mode -- the learner and its actors as threads of one process, no DDS.

# rqf_in_process: RunInProcess (in_process_run.h), also the baseline of the system benchmark.
add_library(rqf_in_process in_process_run.cc)
target_link_libraries(rqf_in_process PUBLIC rqf_learner_engine rqf_actor_worker rqf_config Threads::Threads)

add_executable(rqf-train train_main.cc)
target_link_libraries(rqf-train PRIVATE rqf_in_process CLI11::CLI11 spdlog::spdlog)
