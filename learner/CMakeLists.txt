# rqf_learner_core: what the learner holds besides the learning core — replay, rate limiting, the
# experiment schedule — free of DDS so that it is testable in one process.
add_library(rqf_learner_core
  replay_buffer.cc
  rate_limiter.cc
)
target_link_libraries(rqf_learner_core PUBLIC rqf_core)
