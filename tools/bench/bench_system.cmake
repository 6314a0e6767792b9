add_executable(rqf-bench-system bench_system.cc blas_kernel.cc cpu_info.cc)
target_link_libraries(rqf-bench-system PRIVATE rqf_launch rqf_in_process rqf_transport_config rqf_config rqf_process
                      CLI11::CLI11)
target_compile_definitions(rqf-bench-system PRIVATE RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                           RQF_LEARNER_BINARY="$<TARGET_FILE:rqf-learner>" RQF_ACTOR_BINARY="$<TARGET_FILE:rqf-actor>")
add_dependencies(rqf-bench-system rqf-learner rqf-actor)
