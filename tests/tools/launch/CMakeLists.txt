# The runtime end to end: rqf-launch with the real rqf-learner and rqf-actor processes over real DDS.
rqf_add_test(NAME launch_test SOURCES launch_test.cc ${PROJECT_SOURCE_DIR}/tests/integration/child_process.cc
             LABELS integration TIMEOUT 900)
target_compile_definitions(launch_test PRIVATE RQF_LAUNCH_BINARY="$<TARGET_FILE:rqf-launch>"
                           RQF_ACTOR_BINARY="$<TARGET_FILE:rqf-actor>" RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(launch_test rqf-launch rqf-learner rqf-actor)

# The launcher's parts that need no process: the progress line, the ETA, eval.csv's last row.
rqf_add_test(NAME run_progress_test SOURCES run_progress_test.cc LIBS rqf_launch LABELS unit TIMEOUT 60)

# The launcher's watch for a run that makes no progress while not paused.
rqf_add_test(NAME stall_watch_test SOURCES stall_watch_test.cc LIBS rqf_launch LABELS unit TIMEOUT 60)
