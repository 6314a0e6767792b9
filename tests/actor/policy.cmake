rqf_add_test(NAME acting_policy_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/acting_policy_test.cc LIBS rqf_policy LABELS unit)
rqf_add_test(NAME episode_runner_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/episode_runner_test.cc LIBS rqf_actor_core rqf_core LABELS unit)
rqf_add_test(NAME actor_worker_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/actor_worker_test.cc
             LIBS rqf_actor_worker rqf_config LABELS unit TIMEOUT 120)
rqf_add_test(NAME checkpoint_policy_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/checkpoint_policy_test.cc
             LIBS rqf_actor_worker rqf_config LABELS unit)
