rqf_add_test(NAME replay_buffer_test SOURCES replay_buffer_test.cc LIBS rqf_learner_core LABELS unit)
rqf_add_test(NAME rate_limiter_test SOURCES rate_limiter_test.cc LIBS rqf_learner_core LABELS unit)
rqf_add_test(NAME sample_validator_test SOURCES sample_validator_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME epsilon_schedule_test SOURCES epsilon_schedule_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME experiment_schedule_test SOURCES experiment_schedule_test.cc LIBS rqf_learner_engine LABELS unit
             TIMEOUT 60)
rqf_add_test(NAME evaluation_rounds_test SOURCES evaluation_rounds_test.cc LIBS rqf_learner_engine LABELS unit
             TIMEOUT 60)
rqf_add_test(NAME csv_writer_test SOURCES csv_writer_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME learner_engine_test SOURCES learner_engine_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 120)
rqf_add_test(NAME replay_snapshot_test SOURCES replay_snapshot_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME learner_checkpoint_test SOURCES learner_checkpoint_test.cc LIBS rqf_learner_engine LABELS unit
             TIMEOUT 60)
