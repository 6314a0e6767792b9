# Tests of tools/: each subfolder joins once it has a CMakeLists.txt.
foreach(dir detect experiment launch record replay report train)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
