# rqf-experiment (Python 3): the grid algorithm x seed through rqf-launch. Copied into this build folder with
# the paths of the source tree (the schedules' configs) and of this build's rqf-launch filled in; it reads
# configs with tools/report's textproto.py and run_data.py (build/tools/report/, next to this folder).
foreach(module experiment_spec.py run_state.py)
  configure_file(${module} ${CMAKE_CURRENT_BINARY_DIR}/${module} COPYONLY)
endforeach()
set(RQF_SOURCE_DIR ${PROJECT_SOURCE_DIR})
set(RQF_LAUNCH_BINARY ${CMAKE_BINARY_DIR}/tools/launch/rqf-launch)
configure_file(rqf_experiment.py ${CMAKE_CURRENT_BINARY_DIR}/rqf-experiment @ONLY
               FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ
                                WORLD_EXECUTE)
add_custom_target(rqf-experiment)
add_dependencies(rqf-experiment rqf-launch rqf-report)
