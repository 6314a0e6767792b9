rqf_add_test(NAME replay_buffer_test SOURCES replay_buffer_test.cc LIBS rqf_learner_core LABELS unit)
rqf_add_test(NAME rate_limiter_test SOURCES rate_limiter_test.cc LIBS rqf_learner_core LABELS unit)
