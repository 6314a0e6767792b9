rqf_add_test(NAME replay_buffer_test SOURCES replay_buffer_test.cc LIBS rqf_learner_core LABELS unit)
rqf_add_test(NAME n_step_returns_test SOURCES n_step_returns_test.cc LIBS rqf_learner_core LABELS unit)
rqf_add_test(NAME applied_action_marks_test SOURCES applied_action_marks_test.cc LIBS rqf_learner_core LABELS unit)
rqf_add_test(NAME rate_limiter_test SOURCES rate_limiter_test.cc LIBS rqf_learner_core LABELS unit)
rqf_add_test(NAME sample_validator_test SOURCES sample_validator_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME actor_ledger_test SOURCES actor_ledger_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME lost_transitions_credit_test SOURCES lost_transitions_credit_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME epsilon_schedule_test SOURCES epsilon_schedule_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME malfunction_detector_test SOURCES malfunction_detector_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 120)
rqf_add_test(NAME learner_detection_test SOURCES learner_detection_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 120)
rqf_add_test(NAME learner_applied_target_test SOURCES learner_applied_target_test.cc LIBS rqf_learner_engine LABELS unit
             TIMEOUT 120)
rqf_add_test(NAME experiment_schedule_test SOURCES experiment_schedule_test.cc LIBS rqf_learner_engine LABELS unit
             TIMEOUT 60)
rqf_add_test(NAME evaluation_rounds_test SOURCES evaluation_rounds_test.cc LIBS rqf_learner_engine LABELS unit
             TIMEOUT 60)
rqf_add_test(NAME csv_writer_test SOURCES csv_writer_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME learner_metrics_test SOURCES learner_metrics_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME learner_engine_test SOURCES learner_engine_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 120)
rqf_add_test(NAME operator_command_test SOURCES operator_command_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME replay_snapshot_test SOURCES replay_snapshot_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME learner_checkpoint_test SOURCES learner_checkpoint_test.cc LIBS rqf_learner_engine LABELS unit
             TIMEOUT 60)

# rqf-learner as a real process over real DDS; the test plays the actors (label integration).
rqf_add_test(NAME learner_process_test SOURCES learner_process_test.cc ${PROJECT_SOURCE_DIR}/tests/integration/child_process.cc
             LIBS rqf_learner_engine rqf_transport rqf_config LABELS integration TIMEOUT 600)
target_compile_definitions(learner_process_test PRIVATE RQF_LEARNER_BINARY="$<TARGET_FILE:rqf-learner>"
                           RQF_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(learner_process_test rqf-learner)
rqf_add_test(NAME checksummed_file_test SOURCES checksummed_file_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME run_identity_test SOURCES run_identity_test.cc LIBS rqf_learner_engine LABELS unit TIMEOUT 60)
rqf_add_test(NAME learner_resume_fallback_test SOURCES learner_resume_fallback_test.cc LIBS rqf_learner_engine
             LABELS unit TIMEOUT 120)
rqf_add_test(NAME team_learner_test SOURCES team_learner_test.cc LIBS rqf_learner_engine LABELS unit)
