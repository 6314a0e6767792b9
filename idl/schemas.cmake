# The on-disk schemas: every *.proto in idl/ (config, checkpoint, recording) compiled into one library,
# rqf_schemas. protoc runs with idl/ as its import root (imports read `import "config.proto";`) and writes
# into <build>/idl/, so code includes the generated headers as "idl/config.pb.h" from the build root.
find_package(Protobuf REQUIRED)

file(GLOB RQF_PROTO_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.proto)
add_library(rqf_schemas STATIC ${RQF_PROTO_FILES})
protobuf_generate(TARGET rqf_schemas LANGUAGE cpp)
target_include_directories(rqf_schemas PUBLIC ${PROJECT_BINARY_DIR} ${Protobuf_INCLUDE_DIRS})
target_link_libraries(rqf_schemas PUBLIC protobuf::libprotobuf)
set_target_properties(rqf_schemas PROPERTIES POSITION_INDEPENDENT_CODE ON)
# Generated code is protoc's, not ours to keep -Wextra clean.
target_compile_options(rqf_schemas PRIVATE -Wno-extra -Wno-unused-parameter)
