# rqf-launch: one run on this machine (learner + actors as supervised processes), tools/launch/launcher.h.
add_library(rqf_launch STATIC managed_process.cc run_progress.cc stall_watch.cc launcher.cc)
target_link_libraries(rqf_launch PUBLIC rqf_transport rqf_config rqf_schemas spdlog::spdlog Threads::Threads)

add_executable(rqf-launch launch_main.cc)
target_link_libraries(rqf-launch PRIVATE rqf_launch rqf_run_identity rqf_transport_config rqf_config rqf_process CLI11::CLI11)
target_compile_definitions(rqf-launch PRIVATE RQF_LEARNER_BINARY="$<TARGET_FILE:rqf-learner>"
                                              RQF_ACTOR_BINARY="$<TARGET_FILE:rqf-actor>")
add_dependencies(rqf-launch rqf-learner rqf-actor)
