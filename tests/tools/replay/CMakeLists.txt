# Tests of tools/replay: the weights hash and offline replay into a learner engine (unit), and rqf-replay
# as a real process, offline and into DDS, checked against rqf-record (integration).
add_library(rqf_replay_test_fixture STATIC replay_fixture.cc)
target_link_libraries(rqf_replay_test_fixture PUBLIC rqf_recording rqf_config GTest::gtest)
target_compile_definitions(rqf_replay_test_fixture PRIVATE RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

rqf_add_test(NAME weights_hash_test SOURCES weights_hash_test.cc LIBS rqf_replay LABELS unit TIMEOUT 60)
rqf_add_test(NAME offline_replay_test SOURCES offline_replay_test.cc LIBS rqf_replay rqf_replay_test_fixture
             LABELS unit TIMEOUT 300)

# rqf-replay as a real process, offline and into DDS, recorded by a real rqf-record (label integration).
rqf_add_test(NAME replay_process_test
             SOURCES replay_process_test.cc ${PROJECT_SOURCE_DIR}/tests/integration/child_process.cc
             LIBS rqf_replay rqf_replay_test_fixture rqf_transport rqf_config LABELS integration TIMEOUT 600)
target_compile_definitions(replay_process_test PRIVATE RQF_RECORD_BINARY="$<TARGET_FILE:rqf-record>"
                           RQF_REPLAY_BINARY="$<TARGET_FILE:rqf-replay>"
                           RQF_LEARNER_BINARY="$<TARGET_FILE:rqf-learner>")
add_dependencies(replay_process_test rqf-record rqf-replay rqf-learner)

# The checked-in recording tests/fixtures/smoke-malfunction.rqfrec: offline and DDS replays reach its weights
# hash, damaged copies give the documented errors, the malfunction's zeros are in it (label integration).
rqf_add_test(NAME fixture_replay_test
             SOURCES fixture_replay_test.cc ${PROJECT_SOURCE_DIR}/tests/integration/child_process.cc
             LIBS rqf_replay rqf_config LABELS integration TIMEOUT 300)
target_compile_definitions(fixture_replay_test PRIVATE RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           RQF_REPLAY_BINARY="$<TARGET_FILE:rqf-replay>"
                           RQF_LEARNER_BINARY="$<TARGET_FILE:rqf-learner>")
add_dependencies(fixture_replay_test rqf-replay rqf-learner)
