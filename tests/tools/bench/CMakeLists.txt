# rqf-bench-run: a tiny whole run (real processes over loopback DDS, ~30 s) whose JSON line must hold every field,
# finite; its values are not checked (the machine may be loaded). `ctest -L bench` runs it alone.
if(TARGET rqf-bench-run)
  add_test(NAME bench_run_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bench_run_test.py)
  set_tests_properties(bench_run_test PROPERTIES LABELS "integration;bench" TIMEOUT 120
                       ENVIRONMENT "RQF_BENCH_RUN=${CMAKE_BINARY_DIR}/tools/bench/rqf-bench-run")
endif()

# rqf-bench-replay, tiny (two small replays, ~1 s): every field there and finite, the values not checked.
if(TARGET rqf-bench-replay)
  add_test(NAME bench_replay_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/bench_replay_test.py)
  set_tests_properties(bench_replay_test PROPERTIES LABELS "unit;bench" TIMEOUT 120
                       ENVIRONMENT "RQF_BENCH_REPLAY=${CMAKE_BINARY_DIR}/tools/bench/rqf-bench-replay")
endif()
