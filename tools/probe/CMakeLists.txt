# rqf-value-probe: the team's Q estimate against the realised return before flips (docs/RESULTS.md).
add_executable(rqf-value-probe value_probe_main.cc)
target_link_libraries(rqf-value-probe PRIVATE rqf_actor_core rqf_actor_worker rqf_learner_engine rqf_config rqf_process CLI11::CLI11
                      spdlog::spdlog)
