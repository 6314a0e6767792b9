# rqf_core: the learning core — basis functions, MLP + Adam, Q-functionals, action maximisation, the
# relational graph, the TD losses and updates (all in learning/), with the thread pool and the BLAS thread
# setting they run on. C++ on Eigen (and oneDNN for the optional bf16 products): no DDS, no MuJoCo.
add_library(rqf_core
  learning/basis.cc
  learning/mlp.cc
  learning/mlp_bf16.cc
  learning/bf16_matmul.cc
  learning/adam.cc
  learning/q_functional.cc
  learning/action_maximizer.cc
  learning/relational_graph.cc
  learning/td_loss.cc
  learning/td_update.cc
  learning/observation_normalizer.cc
  blas_threads.cc
  thread_pool.cc
)
target_link_libraries(rqf_core PUBLIC Eigen3::Eigen spdlog::spdlog Threads::Threads)
# Only omp_set_num_threads from libgomp, without -fopenmp: Eigen would otherwise parallelise its own products.
target_include_directories(rqf_core PRIVATE ${DNNL_INCLUDE_DIR})
target_link_libraries(rqf_core PRIVATE ${DNNL_LIBRARY} ${OpenMP_gomp_LIBRARY})
if(RQF_OPENBLAS)
  target_link_libraries(rqf_core PUBLIC BLAS::BLAS)
endif()
