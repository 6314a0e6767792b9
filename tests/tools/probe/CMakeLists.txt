# rqf-value-probe on a real smoke run (integration).
add_test(NAME value_probe_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/value_probe_test.py)
set_tests_properties(value_probe_test PROPERTIES LABELS integration TIMEOUT 300
                     ENVIRONMENT "RQF_TRAIN=${CMAKE_BINARY_DIR}/tools/train/rqf-train;RQF_PROBE=${CMAKE_BINARY_DIR}/tools/probe/rqf-value-probe;RQF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
