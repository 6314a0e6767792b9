# The in-process mode (tools/train): a real run of the smoke config, scaled down, in one process.
rqf_add_test(NAME in_process_run_test SOURCES in_process_run_test.cc LIBS rqf_in_process rqf_config
             LABELS unit TIMEOUT 300)
target_compile_definitions(in_process_run_test PRIVATE RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
