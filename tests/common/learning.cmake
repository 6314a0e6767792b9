# Unit tests of the learning core (rqf_core): learning/ mirrors common/learning/.
rqf_add_test(NAME basis_test SOURCES learning/basis_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME mlp_test SOURCES learning/mlp_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME bf16_matmul_test SOURCES learning/bf16_matmul_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME mlp_bf16_test SOURCES learning/mlp_bf16_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME td_update_bf16_test SOURCES learning/td_update_bf16_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME observation_normalizer_test SOURCES learning/observation_normalizer_test.cc LIBS rqf_core
             LABELS unit)
rqf_add_test(NAME adam_test SOURCES learning/adam_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME action_maximizer_test SOURCES learning/action_maximizer_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME relational_graph_test SOURCES learning/relational_graph_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME td_update_test SOURCES learning/td_update_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME td_stabilisers_test SOURCES learning/td_stabilisers_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME applied_action_bootstrap_test SOURCES learning/applied_action_bootstrap_test.cc LIBS rqf_core
             LABELS unit)
rqf_add_test(NAME learning_sanity_test SOURCES learning/learning_sanity_test.cc LIBS rqf_core LABELS unit TIMEOUT 600)
rqf_add_test(NAME thread_pool_test SOURCES thread_pool_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME blas_threads_test SOURCES blas_threads_test.cc LIBS rqf_core LABELS unit)
