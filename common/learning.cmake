# rqf_core: the learning core — basis functions, MLP + Adam, Q-functionals, action maximisation, the
# relational graph and the TD updates. Pure C++ on Eigen: no DDS, no MuJoCo.
add_library(rqf_core
  basis.cc
  blas_threads.cc
  mlp.cc
  adam.cc
  q_functional.cc
  action_maximizer.cc
  relational_graph.cc
  thread_pool.cc
  td_loss.cc
  td_update.cc
)
target_link_libraries(rqf_core PUBLIC Eigen3::Eigen spdlog::spdlog Threads::Threads)
if(RQF_OPENBLAS)
  target_link_libraries(rqf_core PUBLIC BLAS::BLAS)
endif()
