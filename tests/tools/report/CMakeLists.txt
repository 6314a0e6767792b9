# rqf-report's tests (Python unittest, Debian's python3 with matplotlib).
add_test(NAME report_parts_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/report_parts_test.py)
set_tests_properties(report_parts_test PROPERTIES LABELS unit TIMEOUT 60
                     ENVIRONMENT "RQF_REPORT_DIR=${CMAKE_BINARY_DIR}/tools/report")
# Real smoke runs (rqf-launch, learner + actors over DDS) into rqf-report.
add_test(NAME report_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/report_test.py)
set_tests_properties(report_test PROPERTIES LABELS integration TIMEOUT 600
                     ENVIRONMENT "RQF_LAUNCH_BINARY=${CMAKE_BINARY_DIR}/tools/launch/rqf-launch;RQF_REPORT=${CMAKE_BINARY_DIR}/tools/report/rqf-report;RQF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# README's `rqf-report --runs exp/*` over fabricated run directories beside rqf-experiment's exp/logs.
add_test(NAME report_runs_glob_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/report_runs_glob_test.py)
set_tests_properties(report_runs_glob_test PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "RQF_REPORT=${CMAKE_BINARY_DIR}/tools/report/rqf-report")
# What rqf-report writes and says: the default output folder, config differences, Fig. 2's final tests, Fig. 3.
add_test(NAME report_output_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/report_output_test.py)
set_tests_properties(report_output_test PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "RQF_REPORT=${CMAKE_BINARY_DIR}/tools/report/rqf-report")
# rqf-strength-table against a hand computation on fabricated runs.
add_test(NAME strength_table_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/strength_table_test.py)
set_tests_properties(strength_table_test PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "RQF_STRENGTH_TABLE=${CMAKE_BINARY_DIR}/tools/report/rqf-strength-table")
# rqf-broken-agent-table against a hand computation on a fabricated run.
add_test(NAME broken_agent_table_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/broken_agent_table_test.py)
set_tests_properties(broken_agent_table_test PROPERTIES LABELS unit TIMEOUT 120
                     ENVIRONMENT "RQF_BROKEN_AGENT_TABLE=${CMAKE_BINARY_DIR}/tools/report/rqf-broken-agent-table")
