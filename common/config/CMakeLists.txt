# common/config: loading, overriding, resolving, validating and hashing the run config (idl/config.proto),
# plus the two small pieces of common/ it stands on: Status (header-only) and the atomic file writer.

# Atomic file replacement (common/atomic_file.h), reused for checkpoints and CSVs.
add_library(rqf_atomic_file STATIC ${CMAKE_CURRENT_SOURCE_DIR}/../atomic_file.cc)

add_library(rqf_config STATIC
  config_defaults.cc
  config_flags.cc
  config_hash.cc
  config_loader.cc
  config_override.cc
  config_validator.cc
  name_suggestion.cc
  text_format_errors.cc)
target_link_libraries(rqf_config PUBLIC rqf_schemas rqf_atomic_file CLI11::CLI11)

# The learning core's specs from a run config, shared by the learner and the actors.
add_library(rqf_config_specs STATIC learning_specs.cc)
target_link_libraries(rqf_config_specs PUBLIC rqf_schemas rqf_core)
