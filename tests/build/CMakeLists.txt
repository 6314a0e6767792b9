# The build itself: every option configures.
add_test(NAME configure_options_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/configure_options_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(configure_options_test PROPERTIES LABELS "unit" TIMEOUT 300)
