# The in-process mode (tools/train): a real run of the smoke config, scaled down, in one process.
rqf_add_test(NAME in_process_run_test SOURCES in_process_run_test.cc LIBS rqf_in_process rqf_config
             LABELS unit TIMEOUT 300)
target_compile_definitions(in_process_run_test PRIVATE RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# --help of rqf-train and the benchmarks shows the defaults.
set(RQF_HELP_DEFAULTS_BINARIES $<TARGET_FILE:rqf-train>)
if(RQF_BENCHMARKS)
  list(APPEND RQF_HELP_DEFAULTS_BINARIES $<TARGET_FILE:rqf-bench-env> $<TARGET_FILE:rqf-bench-learner>
       $<TARGET_FILE:rqf-bench-system>)
endif()
add_test(NAME help_defaults_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/help_defaults_test.sh ${RQF_HELP_DEFAULTS_BINARIES})
set_tests_properties(help_defaults_test PROPERTIES LABELS unit TIMEOUT 60)
