# tests/ mirrors the source folders; each subfolder joins once it has a CMakeLists.txt.
foreach(dir build common actor learner tools integration)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
