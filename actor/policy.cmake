# rqf_policy: the acting policy (Q-functional greedy action + the paper's exploration); no MuJoCo.
add_library(rqf_policy ${CMAKE_CURRENT_LIST_DIR}/acting_policy.cc)
target_link_libraries(rqf_policy PUBLIC rqf_core)

# rqf_actor_core: episodes of the Ant played by the acting policy, recorded as transitions; no DDS.
add_library(rqf_actor_core ${CMAKE_CURRENT_LIST_DIR}/episode_runner.cc)
target_link_libraries(rqf_actor_core PUBLIC rqf_env rqf_policy)

# rqf_actor_worker: one actor's logic (train or eval, K envs) driven by Params and Control, output through
# an ActorSink; no DDS entity (it uses the plain data classes generated from idl/*.idl).
add_library(rqf_actor_worker ${CMAKE_CURRENT_LIST_DIR}/actor_worker.cc ${CMAKE_CURRENT_LIST_DIR}/actor_episode.cc
            ${CMAKE_CURRENT_LIST_DIR}/checkpoint_policy.cc)
target_link_libraries(rqf_actor_worker PUBLIC rqf_env rqf_policy rqf_config_specs rqf_idl rqf_schemas spdlog::spdlog)

# rqf_actor_process: the DDS shell around the worker (actor/actor_process.h), kept apart from main so that
# it is testable; rqf-actor is the process.
add_library(rqf_actor_process STATIC ${CMAKE_CURRENT_LIST_DIR}/actor_process.cc)
target_link_libraries(rqf_actor_process PUBLIC rqf_actor_worker rqf_transport rqf_config spdlog::spdlog)

add_executable(rqf-actor ${CMAKE_CURRENT_LIST_DIR}/actor_main.cc)
target_link_libraries(rqf-actor PRIVATE rqf_actor_process rqf_transport_config rqf_config rqf_process
                      CLI11::CLI11 Threads::Threads)
