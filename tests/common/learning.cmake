# Unit tests of the learning core (rqf_core).
rqf_add_test(NAME basis_test SOURCES basis_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME mlp_test SOURCES mlp_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME adam_test SOURCES adam_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME action_maximizer_test SOURCES action_maximizer_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME relational_graph_test SOURCES relational_graph_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME td_update_test SOURCES td_update_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME thread_pool_test SOURCES thread_pool_test.cc LIBS rqf_core LABELS unit)
rqf_add_test(NAME learning_sanity_test SOURCES learning_sanity_test.cc LIBS rqf_core LABELS unit TIMEOUT 600)
