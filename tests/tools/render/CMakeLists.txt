# rqf-render: frames, tint, returns and video files (unit; the GL cases skip without EGL), and the program on
# a real smoke run (integration).
if(NOT TARGET rqf-render)
  return()
endif()
rqf_add_test(NAME render_test SOURCES render_test.cc LIBS rqf_render LABELS unit)
# Under RQF_SANITIZE: ASan and UBSan check every access, but leak detection is off for this test alone. Mesa's
# llvmpipe keeps allocations until exit from its JIT-compiled code, which has no module name, so LeakSanitizer
# suppressions cannot name them (measured: 224 bytes in 4 allocations, all of them there).
set_tests_properties(render_test PROPERTIES ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0")
add_test(NAME render_cli_test COMMAND ${RQF_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/render_cli_test.py)
set_tests_properties(render_cli_test PROPERTIES LABELS integration TIMEOUT 600
                     ENVIRONMENT "RQF_TRAIN=${CMAKE_BINARY_DIR}/tools/train/rqf-train;RQF_RENDER=${CMAKE_BINARY_DIR}/tools/render/rqf-render;RQF_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
