# rqf-detect-eval: the malfunction detector measured on real Ant episodes (MuJoCo) of a trained policy.
add_executable(rqf-detect-eval detect_eval_main.cc)
target_link_libraries(rqf-detect-eval PRIVATE rqf_actor_worker rqf_learner_engine rqf_config rqf_process CLI11::CLI11
                      spdlog::spdlog)
