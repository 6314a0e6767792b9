# Tests of tools/: each subfolder joins once it has a CMakeLists.txt.
# The Python tests run with Debian's python3 (numpy, matplotlib, onnx and torch from deploy/setup.sh), not a
# python3 that PATH may put first.
set(RQF_PYTHON /usr/bin/python3 CACHE FILEPATH "Python 3 with numpy, matplotlib, onnx and torch (Debian's)")
foreach(dir ctl detect experiment export launch probe record render replay report train)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
if(RQF_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)  # rqf-bench-run's smoke test
  add_subdirectory(bench)
endif()
# Every C++ program checks --log-level (tools/, learner/, actor/ alike).
set(RQF_LOG_LEVEL_BINARIES $<TARGET_FILE:rqf-train>)
foreach(program rqf-learner rqf-actor rqf-launch rqf-record rqf-replay rqf-ctl rqf-detect-eval rqf-export rqf-render
        rqf-value-probe)
  if(TARGET ${program})
    list(APPEND RQF_LOG_LEVEL_BINARIES $<TARGET_FILE:${program}>)
  endif()
endforeach()
add_test(NAME log_level_test COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/log_level_test.sh ${RQF_LOG_LEVEL_BINARIES})
set_tests_properties(log_level_test PROPERTIES LABELS unit TIMEOUT 60)
