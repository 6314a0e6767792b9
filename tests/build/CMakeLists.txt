# The build itself: every option configures.
add_test(NAME configure_options_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/configure_options_test.sh ${PROJECT_SOURCE_DIR})
set_tests_properties(configure_options_test PROPERTIES LABELS "unit" TIMEOUT 300)
# cmake --install, then find_package(rqf) from a project outside, and the installed programs.
add_test(NAME install_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
set_tests_properties(install_test PROPERTIES LABELS "integration" TIMEOUT 600)
