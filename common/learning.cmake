# rqf_core: the learning core — basis functions, MLP + Adam, Q-functionals, action maximisation, the
# relational graph, the TD losses and updates (all in learning/), with the thread pool and the BLAS thread
# setting they run on. Pure C++ on Eigen: no DDS, no MuJoCo.
add_library(rqf_core
  learning/basis.cc
  learning/mlp.cc
  learning/adam.cc
  learning/q_functional.cc
  learning/action_maximizer.cc
  learning/relational_graph.cc
  learning/td_loss.cc
  learning/td_update.cc
  blas_threads.cc
  thread_pool.cc
)
target_link_libraries(rqf_core PUBLIC Eigen3::Eigen spdlog::spdlog Threads::Threads)
if(RQF_OPENBLAS)
  target_link_libraries(rqf_core PUBLIC BLAS::BLAS)
endif()
