# Tests of the Ant environment (actor/, target rqf_env).
rqf_add_test(NAME ant_model_test SOURCES ant_model_test.cc LIBS rqf_env LABELS unit)
rqf_add_test(NAME ant_env_test SOURCES ant_env_test.cc LIBS rqf_env LABELS unit)
rqf_add_test(NAME malfunction_test SOURCES malfunction_test.cc LIBS rqf_env LABELS unit)
rqf_add_test(NAME vector_env_test SOURCES vector_env_test.cc LIBS rqf_env LABELS unit)
rqf_add_test(NAME random_policy_return_test SOURCES random_policy_return_test.cc LIBS rqf_env LABELS unit
             TIMEOUT 600)

# The acting policy's tests, kept in their own file by their owner.
include(${CMAKE_CURRENT_SOURCE_DIR}/policy.cmake)
