# Tests of tools/record: the recording format, writer, reader and conversions (unit), and rqf-record as a
# real process recording a DDS stream this test publishes (integration).
add_library(rqf_recording_test_samples STATIC recording_samples.cc)
target_link_libraries(rqf_recording_test_samples PUBLIC rqf_recording)

rqf_add_test(NAME recording_format_test SOURCES recording_format_test.cc LIBS rqf_recording LABELS unit
             TIMEOUT 60)
rqf_add_test(NAME stream_gaps_test SOURCES stream_gaps_test.cc LIBS rqf_recording LABELS unit TIMEOUT 60)
rqf_add_test(NAME recording_convert_test SOURCES recording_convert_test.cc
             LIBS rqf_recording_test_samples LABELS unit TIMEOUT 60)
rqf_add_test(NAME recording_writer_test SOURCES recording_writer_test.cc
             LIBS rqf_recording_test_samples LABELS unit TIMEOUT 60)
rqf_add_test(NAME recording_reader_test SOURCES recording_reader_test.cc
             LIBS rqf_recording_test_samples LABELS unit TIMEOUT 120)

# rqf-record as a real process over real DDS; the test publishes the run (label integration).
rqf_add_test(NAME record_process_test
             SOURCES record_process_test.cc ${PROJECT_SOURCE_DIR}/tests/integration/child_process.cc
             LIBS rqf_recording_test_samples rqf_transport rqf_config LABELS integration TIMEOUT 300)
target_compile_definitions(record_process_test PRIVATE RQF_RECORD_BINARY="$<TARGET_FILE:rqf-record>"
                           RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(record_process_test rqf-record)
