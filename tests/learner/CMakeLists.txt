rqf_add_test(NAME replay_buffer_test SOURCES replay_buffer_test.cc LIBS rqf_learner_core LABELS unit)
