# rqf-ctl: its command line (unit) and live control of a real run of processes over DDS (integration).
rqf_add_test(NAME command_builder_test SOURCES command_builder_test.cc LIBS rqf_ctl_command LABELS unit TIMEOUT 60)
add_test(NAME ctl_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/ctl_test.py)
set_tests_properties(ctl_test PROPERTIES LABELS integration TIMEOUT 600
                     ENVIRONMENT "RQF_LAUNCH=${CMAKE_BINARY_DIR}/tools/launch/rqf-launch;RQF_CTL=${CMAKE_BINARY_DIR}/tools/ctl/rqf-ctl;RQF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
