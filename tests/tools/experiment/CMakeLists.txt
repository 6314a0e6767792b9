# rqf-experiment's tests (Python unittest): real smoke runs through rqf-launch, interrupted and resumed.
add_test(NAME experiment_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/experiment_test.py)
set_tests_properties(experiment_test PROPERTIES LABELS integration TIMEOUT 600
                     ENVIRONMENT "RQF_EXPERIMENT=${CMAKE_BINARY_DIR}/tools/experiment/rqf-experiment;RQF_LAUNCH_BINARY=${CMAKE_BINARY_DIR}/tools/launch/rqf-launch;RQF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
