# Unit tests of the DDS wrapper (label unit): everything in one process, on loopback/shared memory.
add_library(rqf_transport_test_support STATIC transport_test_support.cc)
target_link_libraries(rqf_transport_test_support PUBLIC rqf_transport rqf_idl)

rqf_add_test(NAME transport_participant_test SOURCES participant_test.cc
             LIBS rqf_transport_test_support CLI11::CLI11 LABELS unit TIMEOUT 120)
rqf_add_test(NAME transport_topic_test SOURCES topic_test.cc
             LIBS rqf_transport_test_support LABELS unit TIMEOUT 60)
rqf_add_test(NAME transport_writer_reader_test SOURCES writer_reader_test.cc
             LIBS rqf_transport_test_support LABELS unit TIMEOUT 180)
