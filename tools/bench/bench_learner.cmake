add_executable(rqf-bench-learner bench_learner.cc flop_peak.cc blas_kernel.cc cpu_info.cc)
target_link_libraries(rqf-bench-learner PRIVATE rqf_core CLI11::CLI11)
target_compile_definitions(rqf-bench-learner PRIVATE RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
