# rqf-export: a checkpoint's policy as ONNX (Debian's libonnx-dev 1.12: the onnx-ml protos on the system's
# Protobuf 3.21, and onnx::checker) or as NumPy .npz arrays, with a probe of the C++ policy's outputs.
find_package(Protobuf REQUIRED)  # ONNX's onnx_proto links protobuf::libprotobuf
find_package(ONNX CONFIG)
if(NOT ONNX_FOUND)
  message(FATAL_ERROR "rqf-export needs Debian's libonnx-dev (deploy/setup.sh installs it), or configure with "
                      "-DRQF_EXPORT=OFF to build without rqf-export")
endif()
find_package(ZLIB REQUIRED)
add_library(rqf_policy_export STATIC export_format.cc policy_onnx.cc policy_probe.cc npz_writer.cc)
target_link_libraries(rqf_policy_export PUBLIC rqf_actor_worker rqf_learner_engine rqf_config onnx onnx_proto
                                               ZLIB::ZLIB)
target_compile_definitions(rqf_policy_export PRIVATE RQF_VERSION="${PROJECT_VERSION}")
add_executable(rqf-export export_main.cc)
target_link_libraries(rqf-export PRIVATE rqf_policy_export rqf_process CLI11::CLI11 spdlog::spdlog)
