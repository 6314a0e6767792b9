# rqf_policy: the acting policy (Q-functional greedy action + the paper's exploration); no MuJoCo.
add_library(rqf_policy ${CMAKE_CURRENT_LIST_DIR}/acting_policy.cc)
target_link_libraries(rqf_policy PUBLIC rqf_core)
