# tools/record: the recording file format (recording_format.h), its writer and reader, the conversions
# between the DDS wire types and the recording messages, and rqf-record, the process that records a run.

# rqf_recording: everything a reader or writer of recordings needs, without DDS entities (the wire types
# of rqf_idl are plain data classes here).
add_library(rqf_recording STATIC
  recording_convert.cc
  recording_format.cc
  recording_reader.cc
  recording_writer.cc
  stream_gaps.cc)
target_link_libraries(rqf_recording PUBLIC rqf_schemas rqf_idl)

add_executable(rqf-record record_main.cc)
target_link_libraries(rqf-record PRIVATE rqf_process rqf_recording rqf_transport_config rqf_config CLI11::CLI11
                      spdlog::spdlog Threads::Threads)
