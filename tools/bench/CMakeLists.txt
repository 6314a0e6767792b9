# Benchmarks: each prints a table and, as its last line, one JSON object (see docs/BENCHMARKS.md).
include(${CMAKE_CURRENT_SOURCE_DIR}/bench_learner.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/bench_env.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/bench_system.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/bench_run.cmake OPTIONAL)
include(${CMAKE_CURRENT_SOURCE_DIR}/bench_replay.cmake OPTIONAL)
