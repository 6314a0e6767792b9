rqf_add_test(NAME acting_policy_test SOURCES ${CMAKE_CURRENT_LIST_DIR}/acting_policy_test.cc LIBS rqf_policy LABELS unit)
