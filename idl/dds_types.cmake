# The DDS wire types: idl/*.idl -> C++ by fastddsgen at build time -> library rqf_idl.
# Generated headers land in ${PROJECT_BINARY_DIR}/idl and are included as "idl/params.h" (the plain
# types, no DDS entities) and "idl/paramsPubSubTypes.h" (the Fast DDS type support, included only by
# common/transport).
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(RQF_FASTDDSGEN fastddsgen REQUIRED)

set(rqf_idl_files transition_batch episode_report params control status command)
set(rqf_idl_out ${PROJECT_BINARY_DIR}/idl)
set(rqf_idl_sources)
foreach(name ${rqf_idl_files})
  set(idl ${CMAKE_CURRENT_SOURCE_DIR}/${name}.idl)
  set(outputs ${rqf_idl_out}/${name}.h ${rqf_idl_out}/${name}.cxx ${rqf_idl_out}/${name}PubSubTypes.h
              ${rqf_idl_out}/${name}PubSubTypes.cxx)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${rqf_idl_out}
    COMMAND ${RQF_FASTDDSGEN} -replace -d ${rqf_idl_out} ${idl}
    DEPENDS ${idl}
    COMMENT "fastddsgen ${name}.idl"
    VERBATIM)
  list(APPEND rqf_idl_sources ${outputs})
endforeach()

add_library(rqf_idl STATIC ${rqf_idl_sources})
# The generated code is eProsima's style, not ours: keep its warnings out of our -Wall -Wextra builds.
set_source_files_properties(${rqf_idl_sources} PROPERTIES COMPILE_OPTIONS "-w")
target_include_directories(rqf_idl PUBLIC ${PROJECT_BINARY_DIR})
target_link_libraries(rqf_idl PUBLIC fastcdr fastrtps)
set_target_properties(rqf_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
