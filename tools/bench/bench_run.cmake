# rqf-bench-run (Python 3): a whole run through rqf-launch against its CPU bound, which rqf-bench-learner and
# rqf-bench-env measure just before it. Copied into this build folder with the paths of this build's programs
# filled in; it reads configs with tools/report's textproto.py (build/tools/report/, next to this folder).
if(TARGET rqf-bench-env AND TARGET rqf-launch)
  set(RQF_SOURCE_DIR ${PROJECT_SOURCE_DIR})
  set(RQF_LAUNCH_BINARY ${CMAKE_BINARY_DIR}/tools/launch/rqf-launch)
  set(RQF_BENCH_LEARNER_BINARY ${CMAKE_CURRENT_BINARY_DIR}/rqf-bench-learner)
  set(RQF_BENCH_ENV_BINARY ${CMAKE_CURRENT_BINARY_DIR}/rqf-bench-env)
  configure_file(bench_run.py ${CMAKE_CURRENT_BINARY_DIR}/rqf-bench-run @ONLY
                 FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                                  WORLD_EXECUTE)
  add_custom_target(rqf-bench-run)  # nothing to compile; `--target rqf-bench-run` builds what it runs
  add_dependencies(rqf-bench-run rqf-launch rqf-bench-learner rqf-bench-env rqf-report)
endif()
