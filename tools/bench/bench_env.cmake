# rqf-bench-env: env steps/s of the Ant 4x2 on one thread (random actions, the Q-functional policy, and the
# raw physics bound), plus the uniform-random policy's mean return.
# Needs the acting policy (rqf_policy, on the learning core rqf_core) for the Q-functional policy.
if(TARGET rqf_env AND TARGET rqf_policy)
  add_executable(rqf-bench-env bench_env.cc cpu_info.cc)
  target_link_libraries(rqf-bench-env PRIVATE rqf_env CLI11::CLI11)
  target_link_libraries(rqf-bench-env PRIVATE rqf_policy rqf_core)
endif()
