# rqf-detect-eval on a real smoke checkpoint.
add_test(NAME detect_eval_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/detect_eval_test.sh ${CMAKE_BINARY_DIR} ${PROJECT_SOURCE_DIR} ${RQF_PYTHON})
set_tests_properties(detect_eval_test PROPERTIES LABELS "integration" TIMEOUT 300)
