# Unit tests of the config loader, the schemas, Status and the atomic file writer (common/status.h and
# common/atomic_file.h are tested here, next to the loader that stands on them). They read the shipped configs
# from the source tree's configs/ folder.
set(RQF_CONFIG_TEST_DEFS RQF_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}/../../..")
rqf_add_test(NAME config_loader_test SOURCES config_loader_test.cc LIBS rqf_config LABELS unit)
rqf_add_test(NAME config_override_test SOURCES config_override_test.cc LIBS rqf_config LABELS unit)
rqf_add_test(NAME config_validator_test SOURCES config_validator_test.cc LIBS rqf_config LABELS unit)
rqf_add_test(NAME config_hash_test SOURCES config_hash_test.cc LIBS rqf_config LABELS unit)
rqf_add_test(NAME config_flags_test SOURCES config_flags_test.cc LIBS rqf_config LABELS unit)
rqf_add_test(NAME shipped_configs_test SOURCES shipped_configs_test.cc LIBS rqf_config LABELS unit)
rqf_add_test(NAME schemas_test SOURCES schemas_test.cc LIBS rqf_config LABELS unit)
rqf_add_test(NAME status_test SOURCES status_test.cc LABELS unit)
rqf_add_test(NAME atomic_file_test SOURCES atomic_file_test.cc LIBS rqf_atomic_file LABELS unit)
foreach(test config_loader_test config_override_test config_validator_test config_hash_test config_flags_test
             shipped_configs_test schemas_test atomic_file_test)
  target_compile_definitions(${test} PRIVATE ${RQF_CONFIG_TEST_DEFS})
endforeach()
